#pragma once
// Rigid transforms. Naming convention: a_from_b maps coordinates of a point in frame b to frame a,
// so world_from_camera * p_in_camera = p_in_world, and a_from_b * b_from_c = a_from_c.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace jr {

struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // unit quaternion
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();         // metres

  Rigid3() = default;
  Rigid3(const Eigen::Quaterniond& q, const Eigen::Vector3d& t)
      : rotation(q.normalized()), translation(t) {}
  Rigid3(const Eigen::Matrix3d& r, const Eigen::Vector3d& t)
      : rotation(Eigen::Quaterniond(r).normalized()), translation(t) {}

  static Rigid3 Identity() { return Rigid3(); }

  Eigen::Matrix3d R() const { return rotation.toRotationMatrix(); }
  Eigen::Matrix4d Matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = R();
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
  Rigid3 Inverse() const {
    const Eigen::Quaterniond qi = rotation.conjugate();
    return Rigid3(qi, -(qi * translation));
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  Rigid3 operator*(const Rigid3& o) const {
    return Rigid3(rotation * o.rotation, rotation * o.translation + translation);
  }
};

// Rotation angle of a rigid transform in radians, in [0, pi].
inline double RotationAngle(const Eigen::Quaterniond& q) {
  const double w = std::min(1.0, std::abs(q.normalized().w()));
  return 2.0 * std::acos(w);
}
inline double RotationAngle(const Rigid3& T) { return RotationAngle(T.rotation); }

// Interpolates between two poses: linear in translation, slerp in rotation, s in [0, 1].
inline Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double s) {
  return Rigid3(a.rotation.slerp(s, b.rotation), (1.0 - s) * a.translation + s * b.translation);
}

// Rotation from roll/pitch/yaw in degrees: R = Rz(yaw) * Ry(pitch) * Rx(roll).
inline Eigen::Quaterniond QuatFromRpyDeg(double roll, double pitch, double yaw) {
  const double k = M_PI / 180.0;
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw * k, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch * k, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll * k, Eigen::Vector3d::UnitX()));
}

// world_from_camera for an optical camera (x right, y down, z forward) at eye looking at target,
// with world direction `up` appearing upwards in the image (up must not be parallel to the view).
inline Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                     const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                // image down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return Rigid3(R, eye);
}

}  // namespace jr
