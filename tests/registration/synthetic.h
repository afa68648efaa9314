#pragma once
// Synthetic correspondences and frames for the registration tests and benchmarks: a pinhole
// camera, points seen at 0.8-4 m, planes with varied normals, SIFT-like descriptors drawn from a
// mixture of clusters (real SIFT descriptors cluster; uniform random vectors would not).
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "frontend/types.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "registration/correspondences.h"
#include "registration/landmarks.h"

namespace jr::test {

inline Eigen::Vector3d RandomUnit(Rng& rng) {
  Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  return v.normalized();
}

inline Rigid3 RandomPose(Rng& rng, double max_angle_deg = 180.0, double max_translation_m = 2.0) {
  const double angle = rng.Uniform(0.0, max_angle_deg) * M_PI / 180.0;
  const Eigen::Vector3d t(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(angle, RandomUnit(rng))),
                t * max_translation_m);
}

inline double TranslationError(const Rigid3& a, const Rigid3& b) {
  return (a.translation - b.translation).norm();
}
inline double RotationErrorDeg(const Rigid3& a, const Rigid3& b) {
  return RotationAngle(a.rotation.conjugate() * b.rotation) * 180.0 / M_PI;
}

// SIFT-like descriptors: rows of 128 non-negative floats with L2 norm 512.
inline cv::Mat RandomDescriptors(Rng& rng, int n, int clusters = 64, int dim = 128) {
  std::vector<std::vector<float>> centres(clusters, std::vector<float>(dim));
  for (auto& c : centres)
    for (auto& v : c)
      v = static_cast<float>(rng.Uniform() < 0.3 ? rng.Uniform(0.5, 1.0) : rng.Uniform(0.0, 0.2));
  cv::Mat out(n, dim, CV_32F);
  for (int r = 0; r < n; ++r) {
    const auto& c = centres[rng.UniformInt(clusters)];
    float* row = out.ptr<float>(r);
    for (int k = 0; k < dim; ++k)
      row[k] = std::max(0.f, c[k] + static_cast<float>(rng.Normal(0.0, 0.15)));
    cv::normalize(out.row(r), out.row(r), 512.0, 0.0, cv::NORM_L2);
  }
  return out;
}

// A copy of `d` with Gaussian noise of `sigma` (in descriptor units, norm 512) added per entry.
inline cv::Mat PerturbDescriptors(Rng& rng, const cv::Mat& d, double sigma) {
  cv::Mat out = d.clone();
  for (int r = 0; r < out.rows; ++r) {
    float* row = out.ptr<float>(r);
    for (int k = 0; k < out.cols; ++k)
      row[k] = std::max(0.f, row[k] + static_cast<float>(rng.Normal(0.0, sigma)));
  }
  return out;
}

struct NoiseModel {
  bool kinect_depth = false;  // add N(0, sigma_Z(Z)) along the viewing ray of 3D points
  double pixel_sigma = 0.0;   // px noise on keypoints
  double normal_sigma = 0.0;  // per-component noise on plane normals
  double offset_sigma = 0.0;  // m, noise on plane offsets
};

// A random point seen by the camera: pixel and depth, with its map position under map_from_camera.
inline void RandomVisiblePoint(Rng& rng, const Intrinsics& K, const Rigid3& map_from_camera,
                               Eigen::Vector2d* uv, double* z, Eigen::Vector3d* p_in_map) {
  *uv = {rng.Uniform(0, K.width - 1), rng.Uniform(0, K.height - 1)};
  *z = rng.Uniform(0.8, 4.0);
  *p_in_map = map_from_camera * K.Backproject(uv->x(), uv->y(), *z);
}

// Point correspondences: `inliers` consistent with map_from_camera (with noise) and `outliers`
// whose landmark is somewhere random in the view; `fraction_2d` of them have no depth.
inline void AddPoints(Rng& rng, const Intrinsics& K, const Rigid3& map_from_camera, int inliers,
                      int outliers, double fraction_2d, const NoiseModel& noise,
                      Correspondences* c) {
  for (int i = 0; i < inliers + outliers; ++i) {
    Eigen::Vector2d uv;
    double z;
    Eigen::Vector3d p_map;
    RandomVisiblePoint(rng, K, map_from_camera, &uv, &z, &p_map);
    if (i >= inliers) {  // the landmark of an outlier is another random point
      Eigen::Vector2d uv2;
      double z2;
      RandomVisiblePoint(rng, K, map_from_camera, &uv2, &z2, &p_map);
    }
    PointMeasurement m;
    m.has_depth = rng.Uniform() >= fraction_2d;
    const double zm = noise.kinect_depth ? z + rng.Normal(0.0, DepthSigma(z)) : z;
    m.p_in_camera = K.Backproject(uv.x(), uv.y(), zm);
    m.uv = uv + Eigen::Vector2d(rng.Normal(0, 1), rng.Normal(0, 1)) * noise.pixel_sigma;
    if (noise.pixel_sigma > 0 && m.has_depth) m.p_in_camera = K.Backproject(m.uv.x(), m.uv.y(), zm);
    m.sigma_z = m.has_depth ? DepthSigma(z) : 0.0;
    PointLandmark l;
    l.id = static_cast<LandmarkId>(c->points.size());
    l.p_in_map = p_map;
    const int idx = static_cast<int>(c->points.size());
    c->points.push_back(MakePointCorrespondence(m, idx, l, idx, K));
  }
}

// A plane in the camera frame facing the camera (d > 0), normal within 70 deg of -z.
inline PlaneMeasurement RandomCameraPlane(Rng& rng) {
  Eigen::Vector3d n;
  do n = RandomUnit(rng);
  while (n.z() > -0.35);
  PlaneMeasurement p;
  p.normal = n;
  p.d = rng.Uniform(0.8, 3.5);
  return p;
}

inline PlaneLandmark PlaneToMap(const PlaneMeasurement& p, const Rigid3& map_from_camera) {
  PlaneLandmark l;
  l.normal = map_from_camera.rotation * p.normal;
  l.d = p.d - l.normal.dot(map_from_camera.translation);
  return l;
}

inline void AddPlanes(Rng& rng, const Rigid3& map_from_camera, int inliers, int outliers,
                      const NoiseModel& noise, Correspondences* c) {
  for (int i = 0; i < inliers + outliers; ++i) {
    PlaneMeasurement m = RandomCameraPlane(rng);
    PlaneLandmark l = PlaneToMap(i < inliers ? m : RandomCameraPlane(rng), map_from_camera);
    m.normal =
        (m.normal + Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()) * noise.normal_sigma)
            .normalized();
    m.d += rng.Normal(0.0, noise.offset_sigma);
    const int idx = static_cast<int>(c->planes.size());
    l.id = idx;
    c->planes.push_back(MakePlaneCorrespondence(m, idx, l, idx));
  }
}

}  // namespace jr::test
