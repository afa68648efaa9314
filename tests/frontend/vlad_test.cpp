#include "frontend/vlad.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "frontend/frontend.h"
#include "frontend/points.h"
#include "frontend/procedural.h"
#include "support/test_util.h"

namespace jr {
namespace {

cv::Mat Descriptors(const cv::Mat& image) {
  return ExtractPoints(image, cv::Mat(), Intrinsics(), PointOptions()).descriptors;
}

const Vocabulary& SmallVocab() {
  static const Vocabulary v = [] {
    cv::Mat all;
    for (uint64_t s = 0; s < 3; ++s)
      all.push_back(Descriptors(MakeProceduralImage(640, 480, 90 + s)));
    KMeansOptions o;
    o.k = 16;
    o.max_iterations = 15;
    return TrainVocabulary(all, o, "sift", "vlad_test procedural seeds 90-92");
  }();
  return v;
}

TEST(Vlad, TrainingIsDeterministic) {
  cv::Mat d = Descriptors(MakeProceduralImage(320, 240, 5));
  ASSERT_GT(d.rows, 50);
  KMeansOptions o;
  o.k = 8;
  const Vocabulary a = TrainVocabulary(d, o, "sift", "x");
  const Vocabulary b = TrainVocabulary(d, o, "sift", "x");
  EXPECT_EQ(cv::norm(a.centres, b.centres, cv::NORM_INF), 0.0);
  o.seed = 2;
  const Vocabulary c = TrainVocabulary(d, o, "sift", "x");
  EXPECT_GT(cv::norm(a.centres, c.centres, cv::NORM_INF), 0.0);
  o.k = d.rows + 1;
  EXPECT_THROW(TrainVocabulary(d, o, "sift", "x"), Error);
  o.k = 8;
  EXPECT_THROW(TrainVocabulary(d, o, "surf", "x"), Error);
  EXPECT_THROW(TrainVocabulary(d, o, "orb", "x"), Error);  // SIFT's 128 columns, ORB needs 256
}

TEST(Vlad, NormalisedAndSelfSimilar) {
  const Vocabulary& vocab = SmallVocab();
  ASSERT_EQ(vocab.k(), 16);
  const cv::Mat d = Descriptors(MakeProceduralImage(200, 200, 300));
  ASSERT_GT(d.rows, 10);
  for (bool power : {false, true}) {
    for (bool intra : {false, true}) {
      VladOptions o;
      o.power_normalise = power;
      o.intra_normalise = intra;
      const std::vector<float> a = ComputeVlad(vocab, d, nullptr, o);
      ASSERT_EQ(a.size(), 16u * 128u);
      double n2 = 0;
      for (float x : a) n2 += x * x;
      EXPECT_NEAR(n2, 1.0, 1e-5);
      EXPECT_NEAR(VladSimilarity(a, ComputeVlad(vocab, d.clone(), nullptr, o)), 1.0, 1e-5);
    }
  }
  // Rows select a subset; an empty set has no descriptor.
  std::vector<int> rows = {0, 1, 2};
  EXPECT_EQ(ComputeVlad(vocab, d, &rows, VladOptions()).size(), 16u * 128u);
  rows.clear();
  EXPECT_TRUE(ComputeVlad(vocab, d, &rows, VladOptions()).empty());
  rows = {d.rows};
  EXPECT_THROW(ComputeVlad(vocab, d, &rows, VladOptions()), Error);
  EXPECT_EQ(VladSimilarity({}, {}), 0.f);
}

TEST(Vlad, RetrievalFindsTheSamePatchAmongDistractors) {
  const Vocabulary& vocab = SmallVocab();
  std::vector<std::vector<float>> database;
  std::vector<cv::Mat> patches;
  for (uint64_t s = 0; s < 10; ++s) {
    patches.push_back(MakeProceduralImage(240, 240, 700 + s));
    database.push_back(ComputeVlad(vocab, Descriptors(patches.back()), nullptr, VladOptions()));
  }
  int hits = 0;
  for (int q = 0; q < 10; ++q) {
    // The same patch seen again: rotated 12 degrees, scaled 1.1, brighter.
    cv::Mat view;
    const cv::Mat rot = cv::getRotationMatrix2D(cv::Point2f(120, 120), 12.0, 1.1);
    cv::warpAffine(patches[static_cast<size_t>(q)], view, rot, cv::Size(240, 240), cv::INTER_LINEAR,
                   cv::BORDER_REFLECT);
    view.convertTo(view, -1, 1.0, 15.0);
    const auto top =
        RetrieveTopK(ComputeVlad(vocab, Descriptors(view), nullptr, VladOptions()), database, 3);
    ASSERT_EQ(top.size(), 3u);
    EXPECT_GE(top[0].second, top[1].second);
    hits += top[0].first == q;
  }
  EXPECT_GE(hits, 9);
}

TEST(Vlad, TopKSkipsEmptyAndOrdersTies) {
  const std::vector<std::vector<float>> db = {{1, 0}, {}, {0, 1}, {1, 0}, {0.6f, 0.8f}};
  const auto top = RetrieveTopK({1, 0}, db, 10);
  ASSERT_EQ(top.size(), 4u);
  EXPECT_EQ(top[0].first, 0);
  EXPECT_EQ(top[1].first, 3);
  EXPECT_EQ(top[2].first, 4);
  EXPECT_EQ(top[3].first, 2);
  EXPECT_TRUE(RetrieveTopK({}, db, 3).empty());
}

TEST(Vlad, FileRoundTripAndMalformedFiles) {
  const Vocabulary& vocab = SmallVocab();
  test::TempDir dir;
  SaveVocabulary(vocab, dir / "v.vocab");
  const Vocabulary back = LoadVocabulary(dir / "v.vocab");
  EXPECT_EQ(back.k(), vocab.k());
  EXPECT_EQ(back.dim(), 128);
  EXPECT_EQ(back.descriptor, "sift");
  EXPECT_EQ(back.source, vocab.source);
  EXPECT_EQ(cv::norm(back.centres, vocab.centres, cv::NORM_INF), 0.0);

  const std::string good = VocabularyToText(vocab);
  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      ParseVocabulary(text, "bad.vocab");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.vocab"), std::string::npos);
    }
  };
  expect_error("", "line 1");
  expect_error("something else\n", "line 1");
  expect_error("jointrecon-vocab 2\n", "unsupported version");
  std::string t = good;
  t.replace(t.find("descriptor sift"), 15, "descriptor surf");
  expect_error(t, "line 2");
  expect_error(good.substr(0, good.find("centres\n") + 8), "end of file");
  expect_error(good.substr(0, good.size() / 2), "line");
  t = good;
  t.replace(t.find("k 16"), 4, "k x6");
  expect_error(t, "line 3");
  t = good;
  const size_t centres = t.find("centres\n") + 8;
  t.insert(t.find('\n', centres), " 1.0");
  expect_error(t, "line 8");
  t = good;
  t.replace(centres, 1, "z");
  expect_error(t, "line 8");
  expect_error(good + "1 2 3\n", "after the last centre");
  EXPECT_THROW(LoadVocabulary(dir / "missing.vocab"), Error);
}

// The committed vocabularies: SIFT (128) for the default front end, ORB (256 unpacked bits) for
// points.detector = "orb"; the front end refuses a vocabulary of the other kind by name.
TEST(Vlad, CommittedVocabulariesMatchTheirDetectors) {
  const std::filesystem::path dir = test::SourceDir() / "scenes" / "vocab";
  const Vocabulary sift = LoadVocabulary(dir / "default_k64.vocab");
  EXPECT_EQ(sift.descriptor, "sift");
  EXPECT_EQ(sift.dim(), PointOptions().DescriptorDim());
  const Vocabulary orb = LoadVocabulary(dir / "orb_k64.vocab");
  PointOptions o;
  o.detector = "orb";
  EXPECT_EQ(orb.descriptor, o.DescriptorName());
  EXPECT_EQ(orb.dim(), o.DescriptorDim());
  EXPECT_EQ(orb.k(), 64);
  FrameFeatures f;
  try {
    ComputeSegmentVlads(orb, "sift", VladOptions(), &f);
    ADD_FAILURE() << "an ORB vocabulary was accepted for SIFT descriptors";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("orb"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jr
