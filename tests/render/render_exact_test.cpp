// Ground truth must be exact: the renderer's depth, masks and projections are checked against
// closed-form geometry (camera.h conventions), and written sequences against their own poses.
#include <gtest/gtest.h>

#include <cmath>

#include "core/fs.h"
#include "io/groundtruth.h"
#include "render/render_sequence.h"
#include "render/renderer.h"
#include "scene/render_mesh.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr {
namespace {

RenderMesh FlatQuad(double sx, double sy) {
  Shape s;
  s.type = Shape::Type::kQuad;
  s.size = {sx, sy, 0};
  s.material.kind = Material::Kind::kColor;
  return BuildRenderMesh(s, 1);
}

TEST(RendererExact, SlantedPlaneDepthEqualsRayPlaneIntersectionAtPixelCentres) {
  Intrinsics K;  // 640x480, 525, 319.5, 239.5
  K.cx = 317.3;  // off-centre principal point: catches any half-pixel or centring error
  K.cy = 242.1;
  Renderer r(K);
  const int mesh = r.AddMesh(FlatQuad(40, 40));
  // Plane through (0,0,2.5) in the camera frame, tilted 35 deg about x and 20 deg about y.
  const Rigid3 camera_from_plane(QuatFromRpyDeg(35, 20, 0), Eigen::Vector3d(0.1, -0.05, 2.5));
  const RenderedImages img =
      r.Render(Rigid3::Identity(), {{mesh, camera_from_plane, 7}}, Eigen::Vector3d(0, 0, -1), 0.5);
  const Eigen::Vector3d n = camera_from_plane.R().col(2);
  const double d = -n.dot(camera_from_plane.translation);  // n.x + d = 0
  double max_err = 0;
  int hits = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const float z = img.depth.at<float>(v, u);
      ASSERT_GT(z, 0.f) << "the plane covers the whole view, pixel " << u << "," << v;
      const Eigen::Vector3d ray = K.Ray(u, v);
      const double z_true = -d / n.dot(ray);
      max_err = std::max(max_err, std::abs(z - z_true));
      ++hits;
      ASSERT_EQ(img.ids.at<uint16_t>(v, u), 7);
    }
  }
  EXPECT_EQ(hits, K.width * K.height);
  EXPECT_LT(max_err, 0.5e-3) << "max depth error " << max_err << " m";
  RecordProperty("max_depth_error_m", std::to_string(max_err));
}

// Coverage of a box face must equal the analytic point-in-polygon test at pixel centres, and the
// corner estimated from the rendered edges must lie where the intrinsics put it.
TEST(RendererExact, BoxCornerProjectsWhereIntrinsicsPutIt) {
  Intrinsics K;
  Renderer r(K);
  Shape box;
  box.type = Shape::Type::kBox;
  box.size = {0.8, 0.6, 0.3};
  box.material.kind = Material::Kind::kColor;
  const int mesh = r.AddMesh(BuildRenderMesh(box, 1));
  // Front face (-z of the box towards the camera after a small in-plane rotation).
  const Rigid3 camera_from_box(QuatFromRpyDeg(180, 0, 7.3), Eigen::Vector3d(0.031, -0.017, 2.0));
  const RenderedImages img =
      r.Render(Rigid3::Identity(), {{mesh, camera_from_box, 3}}, Eigen::Vector3d(0, 0, -1), 0.5);
  // The face nearest the camera: box z = +0.15 maps to camera z = 2 - 0.15 after the 180 deg roll.
  std::vector<Eigen::Vector2d> corners;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d p_box(sx * 0.4, sy * 0.3, 0.15);
      corners.push_back(K.Project(camera_from_box * p_box));
    }
  }
  // Polygon order: (-,-), (+,-), (+,+), (-,+).
  const std::vector<Eigen::Vector2d> poly = {corners[0], corners[2], corners[3], corners[1]};
  auto signed_dist = [&](const Eigen::Vector2d& p, int e) {
    const Eigen::Vector2d a = poly[static_cast<size_t>(e)],
                          b = poly[static_cast<size_t>((e + 1) % 4)];
    const Eigen::Vector2d dir = (b - a).normalized();
    return dir.x() * (p.y() - a.y()) - dir.y() * (p.x() - a.x());
  };
  // Orientation sign of the polygon.
  const double orient = signed_dist(poly[2], 0) > 0 ? 1.0 : -1.0;
  int checked = 0, mismatches = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      double min_abs = 1e9;
      bool inside = true;
      for (int e = 0; e < 4; ++e) {
        const double s = orient * signed_dist(Eigen::Vector2d(u, v), e);
        min_abs = std::min(min_abs, std::abs(s));
        inside = inside && s > 0;
      }
      if (min_abs < 0.01) continue;  // within 1/100 px of an edge: either answer is exact enough
      ++checked;
      mismatches += inside != (img.ids.at<uint16_t>(v, u) == 3);
    }
  }
  EXPECT_GT(checked, 300000);
  EXPECT_EQ(mismatches, 0) << "pixels whose coverage disagrees with the analytic face";
  // Estimate the top-left corner from the two rendered edges meeting there: per row/column, the
  // first covered pixel centre; a least-squares line through the transitions, then intersect.
  auto fit_edge = [&](bool rows, int from, int to, bool from_low) {
    std::vector<Eigen::Vector2d> pts;  // (t, s) with s the transition coordinate
    for (int t = from; t <= to; ++t) {
      const int n = rows ? K.width : K.height;
      int prev = -1;
      for (int i0 = 0; i0 < n; ++i0) {
        const int i = from_low ? i0 : n - 1 - i0;
        const bool on = rows ? img.ids.at<uint16_t>(t, i) == 3 : img.ids.at<uint16_t>(i, t) == 3;
        if (on) {
          prev = i;
          break;
        }
      }
      if (prev < 0) continue;
      pts.emplace_back(t, from_low ? prev - 0.5 : prev + 0.5);
    }
    // s = a t + b
    Eigen::MatrixXd A(pts.size(), 2);
    Eigen::VectorXd y(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      A(static_cast<int>(i), 0) = pts[i].x();
      A(static_cast<int>(i), 1) = 1;
      y(static_cast<int>(i)) = pts[i].y();
    }
    return Eigen::Vector2d(A.colPivHouseholderQr().solve(y));
  };
  // Leftmost-topmost analytic corner and its two edges.
  size_t tl = 0;
  for (size_t i = 1; i < poly.size(); ++i) {
    if (poly[i].x() + poly[i].y() < poly[tl].x() + poly[tl].y()) tl = i;
  }
  const Eigen::Vector2d c = poly[tl];
  // Left edge: rows below the corner, transition from the left. Top edge: columns right of it.
  const Eigen::Vector2d left =
      fit_edge(true, static_cast<int>(c.y()) + 10, static_cast<int>(c.y()) + 150, true);
  const Eigen::Vector2d top =
      fit_edge(false, static_cast<int>(c.x()) + 10, static_cast<int>(c.x()) + 250, true);
  // left: u = a1 v + b1; top: v = a2 u + b2.
  const double u_c = (left(0) * top(1) + left(1)) / (1 - left(0) * top(0));
  const double v_c = top(0) * u_c + top(1);
  const double err = (Eigen::Vector2d(u_c, v_c) - c).norm();
  EXPECT_LT(err, 0.05) << "estimated corner (" << u_c << ", " << v_c << ") vs analytic (" << c.x()
                       << ", " << c.y() << ")";
  RecordProperty("corner_error_px", std::to_string(err));
}

}  // namespace
}  // namespace jr
