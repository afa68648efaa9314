#pragma once
// VLAD segment descriptors (Jegou et al., "Aggregating local image descriptors into compact
// codes", TPAMI 2012; intra-normalisation from Arandjelovic & Zisserman, "All about VLAD", CVPR
// 2013). The paper ("Moving Object Detection") describes each segment by the VLAD of its point
// features and finds candidate matches between segments by descriptor similarity.
//
// Vocabulary file (docs/frontend.md), text, one header line per field, then one centre per line:
//   jointrecon-vocab 1
//   descriptor sift            (or rootsift, orb: what the centres were trained on)
//   k 64
//   dim 128
//   seed 1
//   source <free text, one line: what it was trained on>
//   centres
//   <k lines of dim numbers>
#include <cstdint>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <utility>
#include <vector>

namespace jr {

inline constexpr const char* kVocabFormat = "jointrecon-vocab";
inline constexpr int kVocabVersion = 1;

// Floats per descriptor of a descriptor kind: 128 for "sift" and "rootsift", 256 for "orb"
// (unpacked bits), 0 for a name that is not a descriptor kind.
int DescriptorDimOf(const std::string& descriptor);

struct Vocabulary {
  cv::Mat centres;                  // CV_32F, k x dim
  std::string descriptor = "sift";  // "sift", "rootsift" or "orb" (PointOptions::DescriptorName)
  uint64_t seed = 0;                // k-means seed it was trained with
  std::string source;               // provenance, one line
  int k() const { return centres.rows; }
  int dim() const { return centres.cols; }
};

struct KMeansOptions {
  int k = 64;               // clusters, >= 1
  int max_iterations = 50;  // Lloyd iterations, >= 1
  int max_samples = 50000;  // descriptors used (a seeded subsample when more), >= k
  uint64_t seed = 1;        // k-means++ seeding and subsampling
  double tolerance = 1e-4;  // stop when no centre moves more than this (descriptor units)
  void Check() const;
};

// k-means++ seeding and Lloyd iterations, single-threaded and seeded: the same descriptors and
// seed give the same vocabulary bit for bit. descriptors: CV_32F, one per row, rows >= k.
Vocabulary TrainVocabulary(const cv::Mat& descriptors, const KMeansOptions& options,
                           const std::string& descriptor_type, const std::string& source);

void SaveVocabulary(const Vocabulary& vocab, const std::filesystem::path& path);
// Throws jr::Error naming the file and line on any malformed content.
Vocabulary LoadVocabulary(const std::filesystem::path& path);
Vocabulary ParseVocabulary(const std::string& text, const std::string& source);
std::string VocabularyToText(const Vocabulary& vocab);

struct VladOptions {
  bool power_normalise = true;  // signed square root of each component (Jegou et al. 2012)
  bool intra_normalise = true;  // L2-normalise each cluster's residual block (Arandjelovic 2013)
  void Check() const {}
};

// VLAD of the given rows of descriptors (all rows when rows is null): k * dim floats,
// L2-normalised; empty when no row is given or all residuals vanish.
std::vector<float> ComputeVlad(const Vocabulary& vocab, const cv::Mat& descriptors,
                               const std::vector<int>* rows, const VladOptions& options);

// Index of the nearest centre (squared Euclidean distance; ties to the lower index).
int NearestCentre(const Vocabulary& vocab, const float* descriptor);

// Dot product (cosine similarity of L2-normalised descriptors); 0 when either is empty or their
// sizes differ.
float VladSimilarity(const std::vector<float>& a, const std::vector<float>& b);

// The k database entries most similar to query, best first, as (index, similarity); empty
// database entries are skipped; ties keep the lower index first.
std::vector<std::pair<int, float>> RetrieveTopK(const std::vector<float>& query,
                                                const std::vector<std::vector<float>>& database,
                                                int k);

}  // namespace jr
