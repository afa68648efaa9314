// The sequence reader and writer: round trip, plain TUM layout, and clear errors on bad input.
#include "io/sequence.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/groundtruth.h"
#include "support/test_util.h"

namespace jr {
namespace {

SequenceInfo SmallInfo() {
  SequenceInfo info;
  info.intrinsics.width = 32;
  info.intrinsics.height = 24;
  info.intrinsics.cx = 15.5;
  info.intrinsics.cy = 11.5;
  info.objects.push_back({1, "box", "box_a", 2});
  return info;
}

void WriteSmall(const std::filesystem::path& dir, int frames) {
  SequenceWriter w(dir, SmallInfo());
  for (int i = 0; i < frames; ++i) {
    cv::Mat bgr(24, 32, CV_8UC3, cv::Scalar(i, 2 * i, 3 * i));
    cv::Mat depth(24, 32, CV_16U, cv::Scalar(5000 + i));
    cv::Mat mask(24, 32, CV_16U, cv::Scalar(0));
    mask(cv::Rect(4, 4, 8, 8)) = 1;
    w.AddFrame(i / 30.0, bgr, depth, mask,
               Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(i * 0.1, 0, 0)),
               {{1, Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, i * 0.01, 1))}});
  }
  w.Finish();
}

TEST(Sequence, WriterReaderRoundTrip) {
  test::TempDir tmp;
  WriteSmall(tmp / "seq", 5);
  const Sequence seq = Sequence::Open(tmp / "seq");
  ASSERT_EQ(seq.NumFrames(), 5);
  EXPECT_TRUE(seq.info().has_sequence_json);
  EXPECT_EQ(seq.info().intrinsics.width, 32);
  ASSERT_EQ(seq.info().objects.size(), 1u);
  EXPECT_EQ(seq.info().objects[0].model, "box_a");
  const RgbdFrame f = seq.Load(3);
  EXPECT_FLOAT_EQ(f.depth.at<float>(0, 0), 5003.0f / 5000.0f);
  EXPECT_EQ(f.rgb.at<cv::Vec3b>(0, 0), cv::Vec3b(3, 6, 9));
  const GroundTruth gt = LoadGroundTruth(seq);
  ASSERT_TRUE(gt.world_from_camera[3].has_value());
  EXPECT_NEAR(gt.world_from_camera[3]->translation.x(), 0.3, 1e-9);
  EXPECT_NEAR(gt.world_from_object.at(1)[4]->translation.y(), 0.04, 1e-9);
  EXPECT_EQ(gt.LoadMask(2, seq.info().intrinsics).at<uint16_t>(5, 5), 1);
  EXPECT_EQ(seq.Checksum(), Sequence::Open(tmp / "seq").Checksum());
}

TEST(Sequence, ChecksumChangesWhenAnImageChanges) {
  test::TempDir tmp;
  WriteSmall(tmp / "seq", 3);
  const std::string before = Sequence::Open(tmp / "seq").Checksum();
  cv::imwrite((tmp / "seq" / "depth" / "000001.png").string(),
              cv::Mat(24, 32, CV_16U, cv::Scalar(7)));
  EXPECT_NE(before, Sequence::Open(tmp / "seq").Checksum());
}

TEST(Sequence, PlainTumLayoutLoadsWithPresetIntrinsicsAndInterpolatedGroundTruth) {
  test::TempDir tmp;
  const auto d = tmp / "tum";
  std::filesystem::create_directories(d / "rgb");
  std::filesystem::create_directories(d / "depth");
  test::WriteFile(
      d / "rgb.txt",
      "# color images\n# file: 'x.bag'\ntimestamp filename\n1.000 rgb/a.png\n1.033 rgb/b.png\n");
  test::WriteFile(d / "depth.txt", "# depth\n1.005 depth/a.png\n1.030 depth/b.png\n");
  test::WriteFile(d / "groundtruth.txt", "# gt\n0.99 0 0 0 0 0 0 1\n1.04 1 0 0 0 0 0 1\n");
  cv::imwrite((d / "rgb" / "a.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((d / "depth" / "a.png").string(), cv::Mat(480, 640, CV_16U, cv::Scalar(10000)));
  const Sequence seq = Sequence::Open(d);
  EXPECT_FALSE(seq.info().has_sequence_json);
  EXPECT_EQ(seq.info().intrinsics.fx, 525.0);
  ASSERT_EQ(seq.NumFrames(), 2);
  EXPECT_EQ(seq.frame(1).depth_path, "depth/b.png");
  EXPECT_FLOAT_EQ(seq.Load(0).depth.at<float>(10, 10), 2.0f);
  const GroundTruth gt = LoadGroundTruth(seq);
  ASSERT_TRUE(gt.world_from_camera[0].has_value());
  EXPECT_NEAR(gt.world_from_camera[0]->translation.x(), 0.01 / 0.05, 1e-9);
  // Frame 1's images are missing: a clear error naming the file.
  try {
    seq.Load(1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb/b.png"), std::string::npos) << e.what();
  }
}

TEST(Sequence, BadInputsGiveErrorsNamingFileAndField) {
  test::TempDir tmp;
  WriteSmall(tmp / "seq", 2);
  const auto d = tmp / "seq";
  // Image size disagreeing with the intrinsics.
  cv::imwrite((d / "rgb" / "000001.png").string(), cv::Mat(10, 10, CV_8UC3));
  try {
    Sequence::Open(d).Load(1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("10x10"), std::string::npos) << e.what();
  }
  // A corrupt PNG.
  test::WriteFile(d / "depth" / "000000.png", "\x89PNG garbage");
  EXPECT_THROW(Sequence::Open(d).Load(0), Error);
  // Malformed TUM line.
  test::WriteFile(d / "rgb.txt", "0.0 rgb/000000.png\n0.033 rgb/000001.png extra\n");
  try {
    Sequence::Open(d);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb.txt:2"), std::string::npos) << e.what();
  }
  // Paths escaping the folder.
  test::WriteFile(d / "rgb.txt", "0.0 ../../etc/passwd\n");
  EXPECT_THROW(Sequence::Open(d), Error);
  // sequence.json with a wrong type / unknown key / absurd size.
  test::WriteFile(d / "rgb.txt", "0.0 rgb/000000.png\n");
  auto json_error = [&](const std::string& text) {
    test::WriteFile(d / "sequence.json", text);
    try {
      Sequence::Open(d);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string base =
      R"({"format":"jointrecon-sequence/1","intrinsics":{"fx":1,"fy":1,"cx":1,"cy":1,"width":32,"height":24})";
  EXPECT_EQ(json_error(base + "}"), "");
  EXPECT_NE(json_error(base + R"(,"fps":"fast"})").find("sequence.json.fps"), std::string::npos);
  EXPECT_NE(json_error(base + R"(,"colour":1})").find("unknown key"), std::string::npos);
  const std::string huge =
      R"({"format":"jointrecon-sequence/1","intrinsics":{"fx":1,"fy":1,"cx":1,"cy":1,"width":100000,"height":100000}})";
  EXPECT_NE(json_error(huge).find("intrinsics.width"), std::string::npos);
  // Missing folder.
  EXPECT_THROW(Sequence::Open(tmp / "nope"), Error);
}

}  // namespace
}  // namespace jr
