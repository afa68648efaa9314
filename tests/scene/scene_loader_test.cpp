// Bad scene files give a clear error naming the file and field; good ones parse as written.
#include <gtest/gtest.h>

#include "core/error.h"
#include "scene/scene.h"
#include "support/test_util.h"

namespace jr {
namespace {

const char* kMinimal = R"({"format": "jointrecon-scene/1", "frames": 10,
  "camera": {"keys": [{"frame": 0, "eye": [0, -2, 1], "target": [0, 0, 0.5]}]},
  "static": [{"type": "quad", "size": [4, 4]}],
  "models": {"m": {"type": "box", "size": [0.2, 0.2, 0.2]}},
  "objects": [{"id": 1, "model": "m", "keys": [{"frame": 0, "position": [0, 0, 0.1]},
                                              {"frame": 5, "position": [0.5, 0, 0.1], "interp": "jump"}]}]})";

std::string ErrorOf(const std::string& text,
                    const std::filesystem::path& file = "/tmp/x/scene.json") {
  try {
    ParseScene(text, file);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

TEST(SceneLoader, MinimalSceneParsesAndJumpTrajectoryHoldsThenJumps) {
  const Scene s = ParseScene(kMinimal, "/tmp/x/scene.json");
  EXPECT_EQ(s.frames, 10);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_NEAR(s.objects[0].trajectory.At(4).translation.x(), 0.0, 1e-12);
  EXPECT_NEAR(s.objects[0].trajectory.At(5).translation.x(), 0.5, 1e-12);
  EXPECT_EQ(FirstMovingFrame(s.objects[0], s.frames), 5);
  // The camera looks at the target: the optical axis (z) points from eye to target.
  const Rigid3 T = s.camera.At(0);
  const Eigen::Vector3d z = T.R().col(2), want = Eigen::Vector3d(0, 2, -0.5).normalized();
  EXPECT_LT((z - want).norm(), 1e-12);
}

TEST(SceneLoader, LinearAndSmoothInterpolation) {
  std::string t = Replace(kMinimal, R"("interp": "jump")", R"("interp": "linear")");
  Scene s = ParseScene(t, "/tmp/x/scene.json");
  EXPECT_NEAR(s.objects[0].trajectory.At(1).translation.x(), 0.1, 1e-12);
  t = Replace(kMinimal, R"("interp": "jump")", R"("interp": "smooth")");
  s = ParseScene(t, "/tmp/x/scene.json");
  const double x1 = s.objects[0].trajectory.At(1).translation.x();
  EXPECT_NEAR(x1, 0.5 * (0.04 * 3 - 2 * 0.008), 1e-12);  // smoothstep(0.2) = 0.104
}

TEST(SceneLoader, UnknownKeyNamesFileAndField) {
  const std::string e =
      ErrorOf(Replace(kMinimal, R"("frames": 10,)", R"("frames": 10, "colour": 3,)"));
  EXPECT_NE(e.find("scene.json.colour"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  const std::string e2 =
      ErrorOf(Replace(kMinimal, R"("size": [4, 4])", R"("size": [4, 4], "sise": 1)"));
  EXPECT_NE(e2.find("static[0].sise"), std::string::npos) << e2;
}

TEST(SceneLoader, WrongTypesNameTheField) {
  std::string e = ErrorOf(Replace(kMinimal, R"("frames": 10)", R"("frames": "ten")"));
  EXPECT_NE(e.find("frames"), std::string::npos) << e;
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
  e = ErrorOf(Replace(kMinimal, R"("size": [4, 4])", R"("size": [4])"));
  EXPECT_NE(e.find("static[0].size"), std::string::npos) << e;
  e = ErrorOf(Replace(kMinimal, R"("model": "m")", R"("model": "nope")"));
  EXPECT_NE(e.find("objects[0].model"), std::string::npos) << e;
  e = ErrorOf("{not json");
  EXPECT_NE(e.find("scene.json:1"), std::string::npos) << e;
  e = ErrorOf(Replace(kMinimal, R"("interp": "jump")", R"("interp": "teleport")"));
  EXPECT_NE(e.find("interp"), std::string::npos) << e;
}

TEST(SceneLoader, AbsurdSizesAreRejected) {
  std::string e = ErrorOf(
      Replace(kMinimal, R"("frames": 10,)",
              R"("frames": 10, "sensor": {"intrinsics": {"width": 100000, "height": 100000}},)"));
  EXPECT_NE(e.find("width"), std::string::npos) << e;
  e = ErrorOf(Replace(kMinimal, R"("frames": 10)", R"("frames": 100000000)"));
  EXPECT_NE(e.find("frames"), std::string::npos) << e;
  e = ErrorOf(Replace(kMinimal, R"("size": [0.2, 0.2, 0.2])", R"("size": [0.2, 0.2, 1e9])"));
  EXPECT_NE(e.find("models.m.size"), std::string::npos) << e;
}

TEST(SceneLoader, MissingAndEscapingMeshPaths) {
  test::TempDir tmp;
  test::WriteFile(tmp / "outside.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  std::filesystem::create_directories(tmp / "scenes");
  test::WriteFile(tmp / "scenes" / "ok.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto file = tmp / "scenes" / "scene.json";
  auto with_mesh = [&](const std::string& path) {
    return Replace(kMinimal, R"({"type": "box", "size": [0.2, 0.2, 0.2]})",
                   R"({"type": "mesh", "path": ")" + path + R"("})");
  };
  EXPECT_EQ(ErrorOf(with_mesh("ok.obj"), file), "");
  std::string e = ErrorOf(with_mesh("missing.obj"), file);
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
  EXPECT_NE(e.find("models.m.path"), std::string::npos) << e;
  e = ErrorOf(with_mesh("../outside.obj"), file);
  EXPECT_NE(e.find("escapes the scene folder"), std::string::npos) << e;
  e = ErrorOf(with_mesh((tmp / "outside.obj").string()), file);
  EXPECT_NE(e.find("relative"), std::string::npos) << e;
  std::filesystem::create_symlink(tmp / "outside.obj", tmp / "scenes" / "link.obj");
  e = ErrorOf(with_mesh("link.obj"), file);
  EXPECT_NE(e.find("outside the scene folder"), std::string::npos) << e;
  e = ErrorOf(
      Replace(
          kMinimal, R"({"type": "quad", "size": [4, 4]})",
          R"({"type": "quad", "size": [4, 4], "material": {"type": "image", "path": "tex.png"}})"),
      file);
  EXPECT_NE(e.find("static[0].material.path"), std::string::npos) << e;
}

TEST(SceneLoader, ShippedScenesAllLoad) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::SourceDir() / "scenes")) {
    if (e.path().extension() != ".json") continue;
    const Scene s = LoadScene(e.path());
    EXPECT_GE(s.frames, 60) << e.path();
    EXPECT_LE(s.frames, 300) << e.path();
    ++n;
  }
  EXPECT_GE(n, 6);
}

}  // namespace
}  // namespace jr
