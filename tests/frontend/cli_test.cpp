// The inspect and vocab commands, run as a user would (needs the jointrecon binary).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "frontend/vlad.h"
#include "io/groundtruth.h"
#include "io/json.h"
#include "support/test_util.h"
#include "tests/frontend/synthetic_scene.h"

namespace jr {
namespace {

namespace fs = std::filesystem;

std::string Bin() { return (test::BinDir() / "jointrecon").string(); }

fs::path WriteRoomSequence(const fs::path& dir) {
  SequenceInfo info;
  SequenceWriter w(dir, info);
  for (int i = 0; i < 2; ++i) {
    test::SynthScene scene = test::RoomScene(true);
    scene.world_from_camera = test::CameraRotation(15.0, 8.0 + 2.0 * i);
    const test::SynthFrame f = test::RenderSynth(scene, true, 30 + static_cast<uint64_t>(i));
    cv::Mat d16;
    f.depth.convertTo(d16, CV_16U, info.depth_scale);
    w.AddFrame(i / 30.0, f.bgr, d16, cv::Mat(), Rigid3(), {});
  }
  w.Finish();
  return dir;
}

TEST(Cli, VocabAndInspect) {
  if (!fs::exists(Bin())) GTEST_SKIP() << "jointrecon not built";
  test::TempDir tmp;
  const fs::path seq = WriteRoomSequence(tmp / "seq");
  const fs::path seq2 = WriteRoomSequence(tmp / "seq2");
  std::string out;
  ASSERT_EQ(test::RunCommand(Bin() + " vocab --quiet --out " + (tmp / "v.vocab").string() + " " +
                                 seq.string() + " " + seq2.string() +
                                 " --frames-per-seq 2 --k 8 --synthetic 1",
                             &out),
            0)
      << out;
  const Vocabulary v = LoadVocabulary(tmp / "v.vocab");
  EXPECT_EQ(v.k(), 8);
  // Both sequences were read (the SEQ... positional takes any number).
  EXPECT_NE(v.source.find("seq (2 frames)"), std::string::npos) << v.source;
  EXPECT_NE(v.source.find("seq2 (2 frames)"), std::string::npos) << v.source;

  ASSERT_EQ(test::RunCommand(Bin() + " inspect " + seq.string() + " --frame 1 --out " +
                                 (tmp / "insp").string() + " --vocab " + (tmp / "v.vocab").string(),
                             &out),
            0)
      << out;
  const Json j = LoadJsonFile(tmp / "insp" / "features.json");
  EXPECT_EQ(j["frame"], 1);
  EXPECT_GE(j["planes"].size(), 3u);
  EXPECT_GT(j["points"].size(), 100u);
  EXPECT_EQ(j["counts"]["segments"], j["segments"].size());
  bool any_vlad = false;
  for (const auto& s : j["segments"]) any_vlad |= s["has_vlad"].get<bool>();
  EXPECT_TRUE(any_vlad);
  const cv::Mat overlay = cv::imread((tmp / "insp" / "overlay.png").string());
  EXPECT_EQ(overlay.cols, 640);
  EXPECT_EQ(overlay.rows, 480);
  EXPECT_FALSE(cv::imread((tmp / "insp" / "segments.png").string(), cv::IMREAD_UNCHANGED).empty());

  // Existing output without --force, a frame out of range, no inputs: errors, not crashes.
  EXPECT_NE(
      test::RunCommand(
          Bin() + " inspect " + seq.string() + " --frame 1 --out " + (tmp / "insp").string(), &out),
      0);
  EXPECT_EQ(
      test::RunCommand(
          Bin() + " inspect " + seq.string() + " --frame 5 --out " + (tmp / "x").string(), &out),
      2);
  EXPECT_NE(out.find("out of range"), std::string::npos);
  EXPECT_EQ(test::RunCommand(Bin() + " vocab --out " + (tmp / "w.vocab").string(), &out), 2);
}

}  // namespace
}  // namespace jr
