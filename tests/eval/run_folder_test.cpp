#include "eval/run_folder.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_util.h"

namespace jr::eval {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(RunFolder, FolderWithOnlyCameraTxtIsValid) {
  test::TempDir dir;
  test::WriteFile(dir / "camera.txt", "1.0 0 0 0 0 0 0 1\n2.0 0 0 1 0 0 0 1\n");
  const RunFolder run = LoadRunFolder(dir.path());
  ASSERT_TRUE(run.camera.has_value());
  EXPECT_EQ(run.camera->size(), 2u);
  EXPECT_FALSE(run.labels.has_value());
  EXPECT_FALSE(run.frames.has_value());
  EXPECT_FALSE(run.timings.has_value());
  EXPECT_TRUE(run.objects.empty());
  EXPECT_EQ(run.MapIds(), (std::vector<int>{0}));
}

TEST(RunFolder, EmptyOrMissingFolderIsAnError) {
  test::TempDir dir;
  EXPECT_NE(ErrorOf([&] { LoadRunFolder(dir.path()); }).find("not a run folder"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadRunFolder(dir / "nope"); }).find("does not exist"),
            std::string::npos);
}

TEST(RunFolder, ReadsEveryFile) {
  test::TempDir dir;
  test::WriteFile(dir / "camera.txt", "1.0 0 0 0 0 0 0 1\n");
  test::WriteFile(dir / "objects" / "2.txt", "1.0 0 0 1 0 0 0 1\n");
  test::WriteFile(dir / "keyframes" / "0.txt", "1.0 0 0 0 0 0 0 1\n");
  test::WriteFile(dir / "frames.csv",
                  "frame,timestamp,status,reason\n0,1.0,ok,\n1,1.1,lost,too few matches, 3 < 10\n");
  test::WriteFile(
      dir / "labels.csv",
      std::string(kLabelsHeader) + "\n0,1.0,point3d,10.5,20,1.25,3,2\n0,1.0,point2d,1,2,0,-1,-1\n");
  test::WriteFile(dir / "map_stats.csv",
                  std::string(kMapStatsHeader) + "\n0,0,1,100,3\n0,2,1,20,0\n");
  test::WriteFile(dir / "timings.csv", "frame,frontend,ba,total\n0,10,5,16\n1,12,4,17.5\n");
  test::WriteFile(dir / "landmarks.csv",
                  std::string(kLandmarksHeader) + "\n2,7,point,0,10.5,20\n0,8,plane,0,3,4\n");
  test::WriteFile(dir / "labels" / "000000.png", "not read by the loader");
  test::WriteFile(dir / "labels" / "notes.txt", "ignored");
  const RunFolder run = LoadRunFolder(dir.path());
  ASSERT_TRUE(run.frames && run.labels && run.map_stats && run.timings && run.landmarks);
  EXPECT_EQ((*run.frames)[1].status, FrameStatus::kLost);
  EXPECT_EQ((*run.frames)[1].reason, "too few matches, 3 < 10");  // the last column takes the rest
  EXPECT_EQ((*run.labels)[0].map, 2);
  EXPECT_FLOAT_EQ((*run.labels)[0].u, 10.5f);
  EXPECT_TRUE((*run.labels)[0].is_3d);
  EXPECT_EQ((*run.labels)[1].map, -1);
  EXPECT_EQ(run.timings->stages, (std::vector<std::string>{"frontend", "ba"}));
  EXPECT_DOUBLE_EQ(run.timings->total_ms[1], 17.5);
  EXPECT_TRUE((*run.landmarks)[1].is_plane);
  EXPECT_EQ(run.label_images.size(), 1u);
  EXPECT_EQ(run.warnings.size(), 1u);  // notes.txt
  EXPECT_EQ(run.MapIds(), (std::vector<int>{0, 2}));
  EXPECT_EQ(LabelImageName(12), "000012.png");
}

TEST(RunFolder, MalformedFilesNameFileLineAndColumn) {
  const std::string h = std::string(kLabelsHeader) + "\n";
  EXPECT_NE(ErrorOf([&] {
              ParseLabelsCsv(h + "0,1.0,point3d,x,2,1,0,0\n", "labels.csv");
            }).find("labels.csv:2: column u"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseLabelsCsv(h + "0,1.0,point4d,1,2,1,0,0\n", "labels.csv");
            }).find("column kind"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseLabelsCsv(h + "0,1.0,point3d,1,2,1,0\n", "labels.csv");
            }).find("expected 8"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseLabelsCsv(h + "0,1.0,point3d,1,2,1,0,-2\n", "labels.csv");
            }).find("map id -2"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseLabelsCsv(h + "1,1,point3d,1,2,1,0,0\n0,1,point3d,1,2,1,0,0\n", "l.csv");
            }).find("sorted"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf([&] { ParseLabelsCsv("frame,u,v\n", "labels.csv"); }).find("labels.csv:1: header"),
      std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseLabelsCsv("", "labels.csv"); }).find("empty file"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseFramesCsv("frame,timestamp,status,reason\n0,1,gone,\n", "f.csv");
            }).find("status"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseTimingsCsv("frame,a,b\n", "t.csv"); }).find("total"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseTimingsCsv("frame,a,total\n0,-1,2\n", "t.csv"); }).find("negative"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseMapStatsCsv(std::string(kMapStatsHeader) + "\n0,-1,1,1,1\n", "m.csv");
            }).find("m.csv:2"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ParseLandmarksCsv(std::string(kLandmarksHeader) + "\n0,1,line,0,1,1\n", "lm.csv");
            }).find("kind"),
            std::string::npos);
}

TEST(RunFolder, ObjectMapZeroIsRejected) {
  test::TempDir dir;
  test::WriteFile(dir / "objects" / "0.txt", "1.0 0 0 1 0 0 0 1\n");
  EXPECT_NE(ErrorOf([&] { LoadRunFolder(dir.path()); }).find("numbered from 1"), std::string::npos);
}

}  // namespace
}  // namespace jr::eval
