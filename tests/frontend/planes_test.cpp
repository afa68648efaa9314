#include "frontend/planes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

struct PlaneCheck {
  int face = 0;
  int true_pixels = 0;
  int detected = -1;  // plane with the largest overlap
  double angle_deg = 180, offset_m = 1e9, coverage = 0;
};

// Per detected plane: majority face and purity. Per true planar face: best plane and its errors.
struct Evaluation {
  std::vector<double> purity;
  std::vector<PlaneCheck> faces;
};

Evaluation Evaluate(const PlaneResult& r, const test::SynthFrame& f, int min_pixels) {
  Evaluation e;
  const int n = static_cast<int>(r.planes.size());
  std::map<int, std::vector<int>> overlap;  // face -> per plane count
  std::map<int, int> face_pixels;
  std::vector<std::map<int, int>> plane_faces(static_cast<size_t>(n));
  for (int v = 0; v < f.face.rows; ++v) {
    for (int u = 0; u < f.face.cols; ++u) {
      const int face = f.face.at<int>(v, u);
      ++face_pixels[face];
      const int k = r.labels.at<int>(v, u);
      if (k < 0) continue;
      ++plane_faces[static_cast<size_t>(k)][face];
      auto& o = overlap[face];
      o.resize(static_cast<size_t>(n));
      ++o[static_cast<size_t>(k)];
    }
  }
  for (int k = 0; k < n; ++k) {
    int best = 0, total = 0;
    for (const auto& [face, c] : plane_faces[static_cast<size_t>(k)]) {
      best = std::max(best, c);
      total += c;
    }
    e.purity.push_back(total ? static_cast<double>(best) / total : 0.0);
  }
  for (const auto& [face, tp] : f.planes) {
    if (face_pixels[face] < min_pixels) continue;
    PlaneCheck c;
    c.face = face;
    c.true_pixels = face_pixels[face];
    auto& o = overlap[face];
    o.resize(static_cast<size_t>(n));
    int best = 0;
    for (int k = 0; k < n; ++k) {
      if (o[static_cast<size_t>(k)] > best) {
        best = o[static_cast<size_t>(k)];
        c.detected = k;
      }
    }
    if (c.detected >= 0) {
      const PlaneMeasurement& p = r.planes[static_cast<size_t>(c.detected)];
      c.angle_deg = std::acos(std::min(1.0, p.normal.dot(tp.normal))) * 180.0 / M_PI;
      c.offset_m = std::fabs(p.d - tp.d);
      c.coverage = static_cast<double>(best) / c.true_pixels;
    }
    e.faces.push_back(c);
  }
  return e;
}

TEST(Planes, RoomWithNoiseMeetsAccuracyAndPurity) {
  const test::SynthScene scene = test::RoomScene();
  const test::SynthFrame f = test::RenderSynth(scene, /*noise=*/true, 7);
  const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
  ASSERT_GE(r.planes.size(), 4u);  // floor, wall, box front and top at least
  const int min_pixels = scene.intrinsics.width * scene.intrinsics.height / 100;
  const Evaluation e = Evaluate(r, f, min_pixels);
  ASSERT_GE(e.faces.size(), 4u);
  for (const PlaneCheck& c : e.faces) {
    SCOPED_TRACE(testing::Message() << "face " << c.face << " pixels " << c.true_pixels);
    ASSERT_GE(c.detected, 0);
    EXPECT_LE(c.angle_deg, 2.0);
    EXPECT_LE(c.offset_m, 0.015);
    EXPECT_GE(c.coverage, 0.85);
  }
  for (size_t k = 0; k < r.planes.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "plane " << k << " pixels " << r.planes[k].pixel_count);
    EXPECT_GE(e.purity[k], 0.95);
    EXPECT_GT(r.planes[k].d, 0.0);
    EXPECT_NEAR(r.planes[k].normal.norm(), 1.0, 1e-9);
    EXPECT_NEAR(r.planes[k].normal.dot(r.planes[k].centroid) + r.planes[k].d, 0.0, 1e-6);
  }
}

TEST(Planes, FarWallStaysOnePlane) {
  // The depth-dependent MSE threshold lets a plane at 5.5 m merge despite ~4 cm noise.
  test::SynthScene scene;
  scene.planes = {{2, 5.5, 2}};
  const test::SynthFrame f = test::RenderSynth(scene, true, 3);
  const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_GE(r.planes[0].pixel_count, 0.95 * 640 * 480);
  EXPECT_LE(std::acos(std::min(1.0, -r.planes[0].normal.z())) * 180 / M_PI, 2.0);
  EXPECT_NEAR(r.planes[0].d, 5.5, 0.015);
}

// An oblique wall 4.3-6.5 m away (its normal 32 deg off the optical axis, as the office's far
// wall in paper_scene3): beyond about 4 m the depth noise along the rays exceeds a block pair's
// narrow extent, so plain fits of small AHC nodes turn edge-on and the part test used to cut the
// wall into pieces tilted by up to 5 deg. With the noise-debiased node fits it stays one plane.
TEST(Planes, ObliqueFarWallIsNotCutIntoTiltedPieces) {
  test::SynthScene scene;
  scene.planes = {{2, 5.0, 2}};
  scene.world_from_camera = test::CameraRotation(20.0, 25.0);
  double worst_deg[2] = {0, 0}, min_cover[2] = {1, 1};
  for (int debias = 0; debias < 2; ++debias) {
    PlaneOptions o;
    o.debias_merge = debias == 1;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const test::SynthFrame f = test::RenderSynth(scene, true, seed);
      const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, o);
      const Evaluation e = Evaluate(r, f, 2000);
      ASSERT_EQ(e.faces.size(), 1u);
      min_cover[debias] = std::min(min_cover[debias], e.faces[0].coverage);
      const test::TruePlane& tp = f.planes.at(e.faces[0].face);
      for (const PlaneMeasurement& p : r.planes) {
        if (p.pixel_count < 640 * 480 / 100) continue;
        worst_deg[debias] = std::max(
            worst_deg[debias], std::acos(std::min(1.0, p.normal.dot(tp.normal))) * 180 / M_PI);
      }
    }
  }
  EXPECT_GT(worst_deg[0], 3.0);  // without the node debiasing: tilted pieces
  EXPECT_LE(worst_deg[1], 1.0);
  EXPECT_GE(min_cover[1], 0.95);
}

TEST(Planes, NarrowFarPlanesAreNotTiltedByDepthNoise) {
  // A thin slab 3.8-4.8 m away, off-axis: its front face is a 0.2 m wide strip whose points the
  // ~2 cm depth noise moves along oblique rays. Plain total least squares tilts its normal by ~3
  // deg; the noise-debiased fit removes most of that, and keeps the grazing side face accurate.
  test::SynthScene scene;
  scene.planes = {{2, 6.0, 6}};
  scene.boxes = {{Eigen::Vector3d(-1.2, -0.8, 3.8), Eigen::Vector3d(-1.0, 0.8, 4.8), 5}};
  const int front = 55, side = 52;
  std::map<int, double> error_deg[2];
  for (int debias = 0; debias < 2; ++debias) {
    PlaneOptions o;
    o.debias_noise = debias == 1;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const test::SynthFrame f = test::RenderSynth(scene, true, seed);
      const Evaluation e = Evaluate(ExtractPlanes(f.depth, scene.intrinsics, o), f, 2000);
      for (const PlaneCheck& c : e.faces) {
        ASSERT_GE(c.detected, 0) << c.face;
        error_deg[debias][c.face] += c.angle_deg / 3.0;
      }
    }
  }
  EXPECT_GT(error_deg[0][front], 1.5);  // the bias is real
  EXPECT_LE(error_deg[1][front], 0.75);
  EXPECT_LE(error_deg[1][side], 0.5);
}

// A table's front edge (a 5 cm strip, id 3) with a wide leg (id 5) directly below it whose front
// face is 2.5 cm further away (10 sigma_Z at 1.3 m, below the pixel discontinuity threshold), seen
// from 0.35 m above; a wall behind. Returns the faces' ids in *edge_face, *leg_face.
test::SynthScene TableEdgeOverLeg(int* edge_face, int* leg_face) {
  test::SynthScene s;
  s.planes = {{2, 3.0, 2}};
  s.boxes = {{Eigen::Vector3d(-0.7, 0.10, 1.30), Eigen::Vector3d(0.7, 0.15, 2.2), 3},
             {Eigen::Vector3d(-0.35, 0.15, 1.325), Eigen::Vector3d(0.35, 0.60, 1.40), 5}};
  *edge_face = 10 * 3 + 1 + 2 * 2;  // the z-lo (front) faces
  *leg_face = 10 * 5 + 1 + 2 * 2;
  return s;
}

TEST(Planes, StepBetweenParallelPlanesIsNotMerged) {
  int edge = 0, leg = 0;
  const test::SynthScene scene = TableEdgeOverLeg(&edge, &leg);
  PlaneOptions before;  // the merge and block tests of this change off: the step is merged
  before.merge_part_test = false;
  before.merge_normal_k_sigma = 0.0;  // later, and also stops this merge on its own
  before.block_bend_k_sigma = 0.0;
  before.block_step_k_sigma = 0.0;
  before.block_mse_eps_m = before.mse_eps_m;
  before.fit_block_region_only = false;
  before.refine_reach_blocks = -1;
  int failed_before = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const test::SynthFrame f = test::RenderSynth(scene, true, seed);
    const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
    const Evaluation e = Evaluate(r, f, 2000);
    const Evaluation b = Evaluate(ExtractPlanes(f.depth, scene.intrinsics, before), f, 2000);
    int found = 0;
    for (const PlaneCheck& c : e.faces) {
      if (c.face != edge && c.face != leg) continue;
      ++found;
      SCOPED_TRACE(testing::Message() << "face " << c.face);
      ASSERT_GE(c.detected, 0);
      EXPECT_LE(c.angle_deg, 1.0);
      EXPECT_LE(c.offset_m, 0.005);
      EXPECT_GE(c.coverage, 0.8);
      EXPECT_GE(e.purity[static_cast<size_t>(c.detected)], 0.98);
    }
    EXPECT_EQ(found, 2);
    // Edge and leg are two different planes.
    int edge_plane = -1, leg_plane = -1;
    for (const PlaneCheck& c : e.faces) {
      if (c.face == edge) edge_plane = c.detected;
      if (c.face == leg) leg_plane = c.detected;
    }
    EXPECT_NE(edge_plane, leg_plane);
    ASSERT_FALSE(r.planes.empty());
    int good_before = 0;
    for (const PlaneCheck& c : b.faces) {
      if (c.face != edge && c.face != leg) continue;
      good_before += c.detected >= 0 && c.angle_deg <= 1.0 && c.coverage >= 0.8 &&
                     b.purity[static_cast<size_t>(c.detected)] >= 0.98;
    }
    failed_before += good_before < 2;
  }
  // Without them the step is bridged: the edge strip is lost (merged into a union that fails the
  // final fit check) or tilted.
  EXPECT_GE(failed_before, 2);
}

// A ball in front of a wall at 1.3 m. Near each point a 10 px block of the ball fits a plane
// within the MSE thresholds (at 1.3 m a block tilted 30 deg off a plane is still within
// mse_eps_m), so the MSE tests alone carve it into facet planes. The merge normal test compares
// each node's normal with the union's against the node's normal noise (about 2 deg for a block
// here) and leaves the ball to the depth segments.
TEST(Planes, BallIsNotCarvedIntoFacets) {
  // "off" is the AHC before the normal test and the node debiasing (debias_merge alone already
  // carves less: 20% of the 0.1 m ball on seed 1 instead of 40%).
  PlaneOptions off;
  off.merge_normal_k_sigma = 0.0;
  off.debias_merge = false;
  for (const double radius : {0.1, 0.2}) {
    test::SynthScene scene;
    scene.planes = {{2, 2.5, 2}};
    scene.spheres = {{Eigen::Vector3d(0.0, 0.0, 1.3 + radius), radius, 4}};
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE(testing::Message() << "radius " << radius << " seed " << seed);
      const test::SynthFrame f = test::RenderSynth(scene, true, seed);
      double on_plane[2] = {0, 0};  // share of the ball's pixels on a plane: test off, on
      for (int on = 0; on < 2; ++on) {
        const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, on ? PlaneOptions() : off);
        int ball = 0, labelled = 0;
        for (int v = 0; v < f.face.rows; ++v) {
          for (int u = 0; u < f.face.cols; ++u) {
            if (f.instance.at<int>(v, u) != 4) continue;
            ++ball;
            labelled += r.labels.at<int>(v, u) >= 0;
          }
        }
        ASSERT_GT(ball, 1000);
        on_plane[on] = static_cast<double>(labelled) / ball;
        if (on) {  // the wall is still one plane
          const Evaluation e = Evaluate(r, f, 640 * 480 / 100);
          ASSERT_EQ(e.faces.size(), 1u);
          ASSERT_GE(e.faces[0].detected, 0);
          EXPECT_LE(e.faces[0].angle_deg, 1.0);
          EXPECT_GE(e.faces[0].coverage, 0.9);
        }
      }
      EXPECT_LE(on_plane[1], 0.05);
      EXPECT_GE(on_plane[0], 0.25);  // measured 0.40-0.77: without the test the ball is carved
    }
  }
}

// A 20 cm box (too small to be a plane) standing on the floor 4 m away, seen from 1.2 m above: the
// floor's points have distance noise sigma_Z |n.r| (about 0.3 sigma_Z there), so a band of 3
// sigma_Z around it (7 cm) takes the box's lower third. With the thresholds in units of the
// distance noise the box keeps it for the depth segments, and the floor stays one plane.
TEST(Planes, BoxOnFarFloorIsNotTakenByTheFloorsNoiseBand) {
  test::SynthScene scene;
  scene.world_from_camera = test::CameraRotation(12.0, 0.0);
  scene.planes = {{1, 1.2, 1}, {2, 7.0, 2}};
  scene.boxes = {{Eigen::Vector3d(-0.1, 1.0, 3.9), Eigen::Vector3d(0.1, 1.2, 4.1), 3}};
  PlaneOptions plain;  // thresholds in units of sigma_Z
  plain.refine_noise_along_normal = false;
  plain.support_noise_along_normal = false;
  PlaneOptions along;  // thresholds in units of the distance noise (the defaults)
  along.refine_noise_along_normal = true;
  along.support_noise_along_normal = true;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(testing::Message() << "seed " << seed);
    const test::SynthFrame f = test::RenderSynth(scene, true, seed);
    double free_share[2] = {0, 0};  // share of the box's pixels on no foreign plane, in no band
    for (int on = 0; on < 2; ++on) {
      const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, on ? along : plain);
      std::vector<char> band(static_cast<size_t>(f.face.total()), 0);
      for (const int i : r.support_pixels) band[static_cast<size_t>(i)] = 1;
      // Planes whose pixels are mostly the box's own (its front face) do not take it away.
      std::vector<int> box_px(r.planes.size(), 0);
      for (int v = 0; v < f.face.rows; ++v) {
        for (int u = 0; u < f.face.cols; ++u) {
          const int k = r.labels.at<int>(v, u);
          if (k >= 0 && f.instance.at<int>(v, u) == 3) ++box_px[static_cast<size_t>(k)];
        }
      }
      int box = 0, free = 0;
      for (int v = 0; v < f.face.rows; ++v) {
        for (int u = 0; u < f.face.cols; ++u) {
          if (f.instance.at<int>(v, u) != 3) continue;
          ++box;
          const int k = r.labels.at<int>(v, u);
          if (k >= 0) {
            free +=
                2 * box_px[static_cast<size_t>(k)] > r.planes[static_cast<size_t>(k)].pixel_count;
          } else {
            free += !band[static_cast<size_t>(v * f.face.cols + u)];
          }
        }
      }
      ASSERT_GT(box, 400);
      free_share[on] = static_cast<double>(free) / box;
      const Evaluation e = Evaluate(r, f, 640 * 480 / 100);
      int floor_checks = 0;
      for (const PlaneCheck& c : e.faces) {
        if (c.face != 10) continue;  // the floor
        ++floor_checks;
        ASSERT_GE(c.detected, 0);
        EXPECT_LE(c.angle_deg, 1.0);
        EXPECT_GE(c.coverage, 0.95) << "option " << on;
      }
      EXPECT_EQ(floor_checks, 1) << "the floor is not among the scored faces";
    }
    EXPECT_LE(free_share[0], 0.8);   // measured 0.71-0.73 on seeds 1-8: the band takes the base
    EXPECT_GE(free_share[1], 0.88);  // measured 0.91-0.92
  }
}

TEST(Planes, Deterministic) {
  const test::SynthScene scene = test::RoomScene(true);
  const test::SynthFrame f = test::RenderSynth(scene, true, 11);
  const PlaneResult a = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
  const PlaneResult b = ExtractPlanes(f.depth, scene.intrinsics, PlaneOptions());
  ASSERT_EQ(a.planes.size(), b.planes.size());
  EXPECT_EQ(cv::countNonZero(a.labels != b.labels), 0);
  for (size_t k = 0; k < a.planes.size(); ++k) {
    EXPECT_EQ(a.planes[k].normal, b.planes[k].normal);
    EXPECT_EQ(a.planes[k].d, b.planes[k].d);
  }
}

TEST(Planes, BlockLevelWithoutRefinement) {
  const test::SynthScene scene = test::RoomScene();
  const test::SynthFrame f = test::RenderSynth(scene, true, 7);
  PlaneOptions o;
  o.refine = false;
  const PlaneResult r = ExtractPlanes(f.depth, scene.intrinsics, o);
  ASSERT_GE(r.planes.size(), 3u);
  const Evaluation e = Evaluate(r, f, 640 * 480 / 100);
  for (double p : e.purity) EXPECT_GE(p, 0.9);
}

TEST(Planes, DegenerateFrames) {
  const Intrinsics k;
  // All invalid.
  PlaneResult r = ExtractPlanes(cv::Mat(480, 640, CV_32F, cv::Scalar(0)), k, PlaneOptions());
  EXPECT_TRUE(r.planes.empty());
  EXPECT_EQ(cv::countNonZero(r.labels >= 0), 0);
  // NaN and infinity everywhere.
  r = ExtractPlanes(cv::Mat(480, 640, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN())),
                    k, PlaneOptions());
  EXPECT_TRUE(r.planes.empty());
  r = ExtractPlanes(cv::Mat(480, 640, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity())),
                    k, PlaneOptions());
  EXPECT_TRUE(r.planes.empty());
  // Empty image.
  r = ExtractPlanes(cv::Mat(), k, PlaneOptions());
  EXPECT_TRUE(r.planes.empty());
  // A single plane filling the view, with NaN holes.
  test::SynthScene scene;
  scene.planes = {{2, 2.0, 2}};
  test::SynthFrame f = test::RenderSynth(scene, true, 5);
  for (int v = 0; v < 480; v += 7) f.depth.at<float>(v, (v * 13) % 640) = std::nanf("");
  r = ExtractPlanes(f.depth, k, PlaneOptions());
  ASSERT_EQ(r.planes.size(), 1u);
  EXPECT_NEAR(r.planes[0].d, 2.0, 0.01);
  // Wrong type / size are errors, not crashes.
  EXPECT_THROW(ExtractPlanes(cv::Mat(480, 640, CV_16U, cv::Scalar(0)), k, PlaneOptions()), Error);
  EXPECT_THROW(ExtractPlanes(cv::Mat(10, 10, CV_32F, cv::Scalar(1)), k, PlaneOptions()), Error);
}

// A wall at 2 m filling the view whose right part (u >= 400) has one pixel without depth in every
// block: those blocks are not part of any block-level region, but their other pixels lie on the
// wall, so the refinement grows the wall into them (up to refine_reach_blocks). When that part
// is another colour, the colour gate keeps the growth out; of the same colour, it does not.
TEST(Planes, ColorStepKeepsTheGrowthOffACoplanarPatchOfAnotherColour) {
  const Intrinsics k;
  cv::Mat depth(k.height, k.width, CV_32F, cv::Scalar(2.0f));
  const int bs = PlaneOptions().block_size;
  for (int v = bs / 2; v < k.height; v += bs) {
    for (int u = 400 + bs / 2; u < k.width; u += bs) depth.at<float>(v, u) = 0.f;
  }
  cv::Mat grey(k.height, k.width, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat two_colours = grey.clone();
  two_colours(cv::Rect(400, 0, k.width - 400, k.height)).setTo(cv::Scalar(40, 180, 40));
  // Wall pixels left and right of u = 400.
  auto count = [&](const PlaneResult& r, int* left, int* right) {
    *left = *right = 0;
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        if (r.labels.at<int>(v, u) != 0) continue;
        ++(u < 400 ? *left : *right);
      }
    }
  };
  PlaneOptions no_gate, gate;
  no_gate.refine_max_color_step = 0.0;
  gate.refine_max_color_step = 35.0;
  int left_off = 0, right_off = 0, left_on = 0, right_on = 0, left_grey = 0, right_grey = 0;
  const PlaneResult off = ExtractPlanes(depth, k, no_gate, nullptr, two_colours);
  const PlaneResult on = ExtractPlanes(depth, k, gate, nullptr, two_colours);
  const PlaneResult same_colour = ExtractPlanes(depth, k, gate, nullptr, grey);
  ASSERT_FALSE(off.planes.empty());
  ASSERT_FALSE(on.planes.empty());
  ASSERT_FALSE(same_colour.planes.empty());
  count(off, &left_off, &right_off);
  count(on, &left_on, &right_on);
  count(same_colour, &left_grey, &right_grey);
  EXPECT_EQ(left_off, 400 * k.height);  // the whole left part is the wall
  // Grown into every pixel with depth of the next block column (the reach is one block).
  EXPECT_EQ(right_off, bs * k.height - k.height / bs);
  EXPECT_EQ(left_on, left_off);
  EXPECT_EQ(right_on, 0);
  EXPECT_EQ(left_grey, left_off);
  EXPECT_EQ(right_grey, right_off);
  // Without an image the gate is off; an image of the wrong type or size is an error.
  const PlaneResult no_image = ExtractPlanes(depth, k, gate);
  int left_none = 0, right_none = 0;
  count(no_image, &left_none, &right_none);
  EXPECT_EQ(right_none, right_off);
  EXPECT_THROW(ExtractPlanes(depth, k, gate, nullptr, cv::Mat(k.height, k.width, CV_8UC1)), Error);
  EXPECT_THROW(ExtractPlanes(depth, k, gate, nullptr, cv::Mat(10, 10, CV_8UC3)), Error);
}

TEST(Planes, OptionsCheckNamesField) {
  PlaneOptions o;
  o.block_size = 1;
  try {
    o.Check();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("planes.block_size"), std::string::npos);
  }
  o = PlaneOptions();
  o.refine_k_sigma = 0;
  EXPECT_THROW(o.Check(), Error);
  o = PlaneOptions();
  o.refine_max_color_step = -1;
  EXPECT_THROW(o.Check(), Error);
  for (const double bad : {0.0, 1.5}) {
    o = PlaneOptions();
    o.noise_along_normal_min = bad;
    try {
      o.Check();
      FAIL() << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("planes.noise_along_normal_min"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace jr
