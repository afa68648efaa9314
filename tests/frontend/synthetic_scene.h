#pragma once
// Analytic RGB-D frames for the front-end tests and benchmarks: axis-aligned planes, boxes and
// spheres in a world frame (x right, y down, z forward, like the camera), ray-cast exactly per
// pixel from a rotated camera at the world origin. Every pixel knows its surface ("face") and
// object ("instance"), and every planar face knows its true plane in the camera frame, so plane
// normals/offsets, purity and depth accuracy can be checked against known answers.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "core/rng.h"
#include "frontend/procedural.h"
#include "geometry/camera.h"

namespace jr::test {

struct AxisPlane {
  int axis = 1;        // world plane x[axis] = value
  double value = 1.0;  // m
  int id = 1;          // instance id (> 0); its face id is 10 * id
};
struct Box {
  Eigen::Vector3d lo, hi;  // m, world, axis aligned
  int id = 3;              // faces 10 * id + 1 + 2 * axis + (hit the hi side)
};
struct Sphere {
  Eigen::Vector3d centre;
  double radius = 0.3;
  int id = 4;  // face 10 * id (not planar)
};

struct SynthScene {
  Intrinsics intrinsics;
  Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();  // rotation; camera at origin
  std::vector<AxisPlane> planes;
  std::vector<Box> boxes;
  std::vector<Sphere> spheres;
  double texture_px_per_m = 400.0;
};

struct TruePlane {
  Eigen::Vector3d normal;  // camera frame, n.x + d = 0, d > 0
  double d = 0.0;
};

struct SynthFrame {
  cv::Mat bgr;         // CV_8UC3
  cv::Mat depth_true;  // CV_32F metres, 0 = nothing hit
  cv::Mat depth;       // depth_true plus Kinect noise sigma_Z(Z) (when noise was asked for)
  cv::Mat instance;    // CV_32S instance id, 0 = nothing
  cv::Mat face;        // CV_32S face id, 0 = nothing
  std::map<int, TruePlane> planes;  // planar face id -> plane in the camera frame
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();  // = depth (rays have z = 1 in camera)
  int instance = 0, face = 0;
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
  Eigen::Vector2d tex = Eigen::Vector2d::Zero();  // m, texture coordinates on the surface
};

inline Hit CastRay(const SynthScene& s, const Eigen::Vector3d& ray_world) {
  Hit best;
  auto tex_of = [](const Eigen::Vector3d& p, int axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    return Eigen::Vector2d(p[a], p[b]);
  };
  for (const AxisPlane& pl : s.planes) {
    if (std::fabs(ray_world[pl.axis]) < 1e-12) continue;
    const double t = pl.value / ray_world[pl.axis];
    if (t <= 0 || t >= best.t) continue;
    best.t = t;
    best.instance = pl.id;
    best.face = 10 * pl.id;
    best.normal_world = Eigen::Vector3d::Zero();
    best.normal_world[pl.axis] = pl.value > 0 ? -1.0 : 1.0;
    best.tex = tex_of(ray_world * t, pl.axis);
  }
  for (const Box& b : s.boxes) {
    double t_near = -1e300, t_far = 1e300;
    int near_axis = -1;
    bool near_hi = false;
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(ray_world[a]) < 1e-12) {
        if (0 < b.lo[a] || 0 > b.hi[a]) miss = true;
        continue;
      }
      double t0 = b.lo[a] / ray_world[a], t1 = b.hi[a] / ray_world[a];
      bool hi = false;
      if (t0 > t1) {
        std::swap(t0, t1);
        hi = true;
      }
      if (t0 > t_near) {
        t_near = t0;
        near_axis = a;
        near_hi = hi;
      }
      t_far = std::min(t_far, t1);
    }
    if (miss || near_axis < 0 || t_near > t_far || t_near <= 0 || t_near >= best.t) continue;
    best.t = t_near;
    best.instance = b.id;
    best.face = 10 * b.id + 1 + 2 * near_axis + (near_hi ? 1 : 0);
    best.normal_world = Eigen::Vector3d::Zero();
    best.normal_world[near_axis] = near_hi ? 1.0 : -1.0;
    best.tex = tex_of(ray_world * t_near, near_axis);
  }
  for (const Sphere& sp : s.spheres) {
    // |t r - c|^2 = R^2
    const double a = ray_world.squaredNorm(), bq = -2.0 * ray_world.dot(sp.centre);
    const double c = sp.centre.squaredNorm() - sp.radius * sp.radius;
    const double disc = bq * bq - 4 * a * c;
    if (disc < 0) continue;
    const double t = (-bq - std::sqrt(disc)) / (2 * a);
    if (t <= 0 || t >= best.t) continue;
    best.t = t;
    best.instance = sp.id;
    best.face = 10 * sp.id;
    const Eigen::Vector3d n = (ray_world * t - sp.centre).normalized();
    best.normal_world = n;
    best.tex = Eigen::Vector2d(std::atan2(n.x(), n.z()) * sp.radius, std::asin(n.y()) * sp.radius);
  }
  return best;
}

inline SynthFrame RenderSynth(const SynthScene& s, bool noise, uint64_t seed) {
  const Intrinsics& k = s.intrinsics;
  SynthFrame f;
  f.bgr = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(0, 0, 0));
  f.depth_true = cv::Mat(k.height, k.width, CV_32F, cv::Scalar(0));
  f.instance = cv::Mat(k.height, k.width, CV_32S, cv::Scalar(0));
  f.face = cv::Mat(k.height, k.width, CV_32S, cv::Scalar(0));
  std::map<int, cv::Mat> textures;
  const Eigen::Matrix3d camera_from_world = s.world_from_camera.transpose();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Hit h = CastRay(s, s.world_from_camera * k.Ray(u, v));
      if (h.face == 0) continue;
      f.depth_true.at<float>(v, u) = static_cast<float>(h.t);
      f.instance.at<int>(v, u) = h.instance;
      f.face.at<int>(v, u) = h.face;
      cv::Mat& tex = textures[h.face];
      if (tex.empty()) tex = MakeProceduralImage(512, 512, 1000 + static_cast<uint64_t>(h.face));
      const int tu =
          ((static_cast<int>(std::floor(h.tex.x() * s.texture_px_per_m)) % 512) + 512) % 512;
      const int tv =
          ((static_cast<int>(std::floor(h.tex.y() * s.texture_px_per_m)) % 512) + 512) % 512;
      // Lambert-like shading by the normal's angle to the view ray keeps faces distinguishable.
      const Eigen::Vector3d ray_c = k.Ray(u, v).normalized();
      const double shade = 0.55 + 0.45 * std::fabs((camera_from_world * h.normal_world).dot(ray_c));
      const cv::Vec3b c = tex.at<cv::Vec3b>(tv, tu);
      f.bgr.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uchar>(c[0] * shade), static_cast<uchar>(c[1] * shade),
                    static_cast<uchar>(c[2] * shade));
      bool is_sphere = false;
      for (const Sphere& sp : s.spheres) is_sphere |= sp.id == h.instance;
      if (!is_sphere && !f.planes.count(h.face)) {
        const Eigen::Vector3d p_world = s.world_from_camera * k.Ray(u, v) * h.t;
        TruePlane tp;
        tp.normal = camera_from_world * h.normal_world;
        tp.d = -h.normal_world.dot(p_world);  // camera at the world origin
        if (tp.d < 0) {
          tp.normal = -tp.normal;
          tp.d = -tp.d;
        }
        f.planes[h.face] = tp;
      }
    }
  }
  f.depth = f.depth_true.clone();
  if (noise) {
    Rng rng(seed);
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        float& z = f.depth.at<float>(v, u);
        if (z > 0) z = static_cast<float>(z + rng.Normal(0.0, DepthSigma(z)));
      }
    }
  }
  return f;
}

// Camera rotation: pitch down by pitch_deg, then yaw by yaw_deg.
inline Eigen::Matrix3d CameraRotation(double pitch_deg, double yaw_deg) {
  const double p = pitch_deg * M_PI / 180.0, y = yaw_deg * M_PI / 180.0;
  return (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(-p, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Floor (id 1) 1.2 m below the camera, wall (id 2) at 4.5 m, a box (id 3) on the floor; optional
// sphere (id 4) floating in front of the wall.
inline SynthScene RoomScene(bool with_sphere = false) {
  SynthScene s;
  s.world_from_camera = CameraRotation(15.0, 8.0);
  s.planes = {{1, 1.2, 1}, {2, 4.5, 2}};
  s.boxes = {{Eigen::Vector3d(-0.5, 0.6, 2.0), Eigen::Vector3d(0.3, 1.2, 2.6), 3}};
  if (with_sphere) s.spheres = {{Eigen::Vector3d(0.9, 0.2, 2.8), 0.35, 4}};
  return s;
}

}  // namespace jr::test
