// The interpenetration check (`jointrecon lint`): objects resting on a table or passing beside a
// solid are clean; an object driven through a static solid or through another object is found
// with its frames and depth.
#include "scene/scene_check.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_util.h"

namespace jr {
namespace {

// A 1 x 1 m table slab (top at z = 0.75) and a static can (radius 0.05, z 0.75-0.87) at
// x = 0.3; a 0.1 m cube resting on the table at frame 0 that slides along +x to `end_x` at
// frame 20 (linear; frame f at x = -0.3 + (end_x + 0.3) f / 20). The cube's bottom is at z = 0.75
// exactly; its centre line passes through the can's axis.
std::string Scene(double end_x, double cube_z = 0.80) {
  return R"({"format": "jointrecon-scene/1", "frames": 21,
  "camera": {"keys": [{"frame": 0, "eye": [0, -2, 1.5], "target": [0, 0, 0.8]}]},
  "static": [{"type": "quad", "size": [4, 4]},
             {"type": "box", "size": [1, 1, 0.05], "position": [0, 0, 0.725]},
             {"type": "cylinder", "radius": 0.05, "height": 0.12, "position": [0.3, 0, 0.81]}],
  "models": {"cube": {"type": "box", "size": [0.1, 0.1, 0.1]},
             "ball": {"type": "sphere", "radius": 0.05}},
  "objects": [{"id": 1, "name": "cube", "model": "cube",
               "keys": [{"frame": 0, "position": [-0.3, 0, )" +
         std::to_string(cube_z) + R"(]},
                        {"frame": 20, "position": [)" +
         std::to_string(end_x) + ", 0, " + std::to_string(cube_z) + R"(]}]}]})";
}

TEST(SceneCheck, ObjectRestingOnTheTableAndStoppingShortOfTheCanIsClean) {
  // Stops at x = 0.2: its face at 0.25 touches the can's surface at 0.25 (depth 0).
  const SceneCheckResult r = CheckInterpenetration(ParseScene(Scene(0.2), "/tmp/x/s.json"));
  EXPECT_TRUE(r.overlaps.empty()) << r.overlaps[0].a << " in " << r.overlaps[0].b;
  EXPECT_EQ(r.pairs_checked, 2);  // the table and the can; the quad is no solid
  EXPECT_EQ(r.pairs_unchecked, 0);
}

TEST(SceneCheck, ObjectDrivenIntoTheCanIsFoundWithFramesAndDepth) {
  // Ends at x = 0.3 (centred on the can): at frame f the cube's face is at -0.25 + 0.03 f, so it
  // is inside the can's surface (x = 0.25) from frame 17 on by 0.03 (f - 16.67) m; a sample's
  // depth is at most the can's radius, 0.05 m, reached once a sample lies on the axis.
  const SceneCheckResult r = CheckInterpenetration(ParseScene(Scene(0.3), "/tmp/x/s.json"));
  ASSERT_EQ(r.overlaps.size(), 1u);
  const Interpenetration& o = r.overlaps[0];
  EXPECT_EQ(o.a, "object 1 cube (model cube)");
  EXPECT_EQ(o.b, "static[2] cylinder");
  // Depth beyond the 5 mm tolerance: frame 17 is 0.01 m in, frame 16 is outside.
  EXPECT_EQ(o.first_frame, 17);
  EXPECT_EQ(o.last_frame, 20);
  EXPECT_EQ(o.frames, 4);
  EXPECT_GE(o.worst_frame, 19);  // from frame 19 on a sample lies on the can's axis
  EXPECT_NEAR(o.max_depth_m, 0.05, 1e-9);
  // A larger tolerance drops the shallow frames.
  SceneCheckOptions loose;
  loose.tolerance_m = 0.035;
  const SceneCheckResult r2 = CheckInterpenetration(ParseScene(Scene(0.3), "/tmp/x/s.json"), loose);
  ASSERT_EQ(r2.overlaps.size(), 1u);
  EXPECT_GE(r2.overlaps[0].first_frame, 18);
}

TEST(SceneCheck, ObjectSunkIntoTheTableAndObjectThroughObjectAreFound) {
  // Standing still 2 cm lower: its bottom is 2 cm inside the slab in every frame.
  const SceneCheckResult sunk =
      CheckInterpenetration(ParseScene(Scene(-0.3, 0.78), "/tmp/x/s.json"));
  ASSERT_EQ(sunk.overlaps.size(), 1u);
  EXPECT_EQ(sunk.overlaps[0].b, "static[1] box");
  EXPECT_EQ(sunk.overlaps[0].first_frame, 0);
  EXPECT_EQ(sunk.overlaps[0].frames, 21);
  EXPECT_NEAR(sunk.overlaps[0].max_depth_m, 0.02, 1e-9);

  // A ball standing on the table at x = 0: the cube (x = -0.3 + 0.025 f) passes through it,
  // overlapping beyond the tolerance in frames 9-15 and centred on it at frame 12.
  std::string t = Scene(0.2);
  const std::string tail = "]}]}";
  ASSERT_EQ(t.substr(t.size() - tail.size()), tail);
  t = t.substr(0, t.size() - 2) + R"(, {"id": 2, "name": "ball", "model": "ball",
      "keys": [{"frame": 0, "position": [0, 0, 0.80]}]}]})";
  const SceneCheckResult both = CheckInterpenetration(ParseScene(t, "/tmp/x/s.json"));
  ASSERT_EQ(both.overlaps.size(), 1u);
  EXPECT_EQ(both.overlaps[0].a, "object 1 cube (model cube)");
  EXPECT_EQ(both.overlaps[0].b, "object 2 ball (model ball)");
  EXPECT_EQ(both.overlaps[0].first_frame, 9);
  EXPECT_EQ(both.overlaps[0].last_frame, 15);
  EXPECT_EQ(both.overlaps[0].worst_frame, 12);
  EXPECT_NEAR(both.overlaps[0].max_depth_m, 0.05, 1e-9);
}

TEST(SceneCheck, MeshObjectIsSampledAtItsVertices) {
  // The shipped cow mesh at scale 0.32 (rpy 90, 0, 0) is 0.541 m tall about its bounding-box
  // centre: standing at z = 0.88 its hooves are 14 cm below the table top (inside the 5 cm slab
  // wherever they cross it); at z = 1.025 it stands on the table.
  auto scene = [](double z) {
    return R"({"format": "jointrecon-scene/1", "frames": 2,
      "camera": {"keys": [{"frame": 0, "eye": [0, -2, 1.5], "target": [0, 0, 0.8]}]},
      "static": [{"type": "box", "size": [1.4, 0.8, 0.05], "position": [0, 0.1, 0.725]}],
      "models": {"spot": {"type": "mesh", "path": "assets/spot/spot_triangulated.obj",
                          "scale": 0.32, "rpy_deg": [90, 0, 0]}},
      "objects": [{"id": 1, "model": "spot", "keys": [{"frame": 0, "position": [0.05, 0, )" +
           std::to_string(z) + R"(], "rpy_deg": [0, 0, -30]}]}]})";
  };
  const std::filesystem::path file = test::SourceDir() / "scenes" / "check.json";
  const SceneCheckResult sunk = CheckInterpenetration(ParseScene(scene(0.88), file));
  ASSERT_EQ(sunk.overlaps.size(), 1u);
  EXPECT_EQ(sunk.overlaps[0].b, "static[0] box");
  EXPECT_EQ(sunk.overlaps[0].frames, 2);
  EXPECT_GT(sunk.overlaps[0].max_depth_m, 0.02);
  EXPECT_TRUE(CheckInterpenetration(ParseScene(scene(1.025), file)).overlaps.empty());
}

TEST(SceneCheck, LintCommandExitsOneOnAnInterpenetrationAndNamesTheBadField) {
  const std::filesystem::path bin = test::BinDir() / "jointrecon";
  if (!std::filesystem::exists(bin)) GTEST_SKIP() << "jointrecon not built";
  test::TempDir tmp;
  auto write = [&](const std::string& name, const std::string& text) {
    test::WriteFile(tmp / name, text);
    return (tmp / name).string();
  };
  const std::string clean = write("clean.json", Scene(0.2)), bad = write("bad.json", Scene(0.3));
  std::string out;
  EXPECT_EQ(test::RunCommand(bin.string() + " lint " + clean, &out), 0) << out;
  EXPECT_NE(out.find("0 interpenetrating pair(s)"), std::string::npos) << out;
  EXPECT_EQ(test::RunCommand(bin.string() + " lint " + clean + " " + bad, &out), 1) << out;
  EXPECT_NE(out.find("object 1 cube (model cube) inside static[2] cylinder: frames 17-20"),
            std::string::npos)
      << out;
  const std::string broken =
      write("broken.json",
            Scene(0.2).replace(Scene(0.2).find("\"frames\": 21"), 12, "\"frames\": \"x\""));
  EXPECT_NE(test::RunCommand(bin.string() + " lint " + broken, &out), 0);
  EXPECT_NE(out.find("broken.json"), std::string::npos) << out;
  EXPECT_NE(out.find("frames"), std::string::npos) << out;
}

// Every shipped scene is physically possible: no object passes through a solid (the toy's hooves
// went through the table and two_objects' can through the static can before they were corrected).
TEST(SceneCheck, ShippedScenesHaveNoInterpenetration) {
  int scenes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(test::SourceDir() / "scenes")) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    ++scenes;
    SceneCheckOptions strict;
    strict.tolerance_m = 0.001;
    const SceneCheckResult r = CheckInterpenetration(LoadScene(entry.path()), strict);
    for (const Interpenetration& o : r.overlaps) {
      ADD_FAILURE() << o.a << " inside " << o.b << ": frames " << o.first_frame << "-"
                    << o.last_frame << ", " << 1000.0 * o.max_depth_m << " mm";
    }
    EXPECT_EQ(r.pairs_unchecked, 0);
  }
  EXPECT_GE(scenes, 6);
}

TEST(SceneCheck, BadOptionsThrow) {
  SceneCheckOptions o;
  o.tolerance_m = 0.0;
  EXPECT_THROW(o.Check(), Error);
  o = SceneCheckOptions();
  o.sample_spacing_m = -1.0;
  EXPECT_THROW(CheckInterpenetration(ParseScene(Scene(0.2), "/tmp/x/s.json"), o), Error);
}

}  // namespace
}  // namespace jr
