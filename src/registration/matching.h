#pragma once
// Correspondence search (paper, "Frame-based Registration" and the prediction-based matching of
// "Segment-based Registration"): SIFT descriptor matching with Lowe's ratio test, exact or
// approximate; plane association under a pose hypothesis; point matching by projection with a
// predicted pose.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "core/distance.h"
#include "frontend/types.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "registration/landmarks.h"

namespace jr {

struct DescriptorMatch {
  int query = -1;        // row of the query (frame) descriptors
  int train = -1;        // row of the train (landmark) descriptors
  float distance = 0.f;  // L2 descriptor distance
};

struct MatcherOptions {
  enum class Method : uint8_t { kExact, kApproximate };
  Method method = Method::kApproximate;
  double ratio = 0.8;          // Lowe ratio on L2 distances, (0, 1]; 1 disables the test
  bool mutual = false;         // exact: the landmark's nearest query must be this query;
                               // approximate: one-to-one (each landmark keeps its closest query)
  double max_distance = 1e30;  // absolute L2 bound on accepted matches, > 0
  // Approximate matcher: an inverted file over a k-means coarse quantiser (Jegou et al.), exact
  // distances inside the probed lists. Deterministic for a given seed.
  int ivf_lists = 0;          // coarse cells; 0 = round(sqrt(n_train)), >= 0
  int ivf_probes = 4;         // cells scanned per query, >= 1 (recall vs speed, see bench)
  int kmeans_iterations = 6;  // Lloyd iterations, >= 1
  int kmeans_sample = 4096;   // training rows sampled for k-means, >= 1
  int exact_below = 512;      // train sets smaller than this are searched exactly, >= 0
  uint64_t seed = 1;          // k-means initialisation
  void Check() const;
};

// A searchable landmark descriptor set. Build once per landmark set, query many times.
class DescriptorIndex {
 public:
  DescriptorIndex(const cv::Mat& train, const MatcherOptions& options);
  // Two nearest neighbours and the ratio test; matches sorted by query.
  std::vector<DescriptorMatch> Match(const cv::Mat& query) const;
  int size() const { return rows_; }
  int dim() const { return dim_; }
  bool approximate() const { return !list_offsets_.empty(); }

 private:
  MatcherOptions options_;
  int rows_ = 0, dim_ = 0;
  std::vector<float> data_;        // train rows (IVF: reordered by list)
  std::vector<int> original_row_;  // IVF: data_ row -> train row
  std::vector<float> centroids_;   // IVF: ivf_lists x dim
  std::vector<int> list_offsets_;  // IVF: lists + 1 offsets into data_ rows
};

// True when two matcher configurations build the same index and match the same way.
bool SameMatcher(const MatcherOptions& a, const MatcherOptions& b);

// Reuses indices across frames. Frame-based registration matches each frame against the
// landmarks of a map's last keyframes, a set that changes only when a keyframe is added or
// landmarks are removed; building the approximate index (k-means) cost more than the matching
// itself. Get() returns the index of an earlier call whose train rows were byte-identical and
// whose options were the same, otherwise builds one (keeping a copy of the rows to compare).
// Results are exactly those of a fresh index: the index is a deterministic function of the rows
// and the options. At most `capacity` indices are kept (least recently used dropped). Not
// thread-safe; a returned reference is valid until the next Get().
class DescriptorIndexCache {
 public:
  explicit DescriptorIndexCache(int capacity = 8) : capacity_(capacity) {}
  const DescriptorIndex& Get(const cv::Mat& train, const MatcherOptions& options);
  int64_t hits() const { return hits_; }
  int64_t misses() const { return misses_; }

 private:
  struct Entry {
    cv::Mat train;  // CV_32F copy of the rows the index was built from
    MatcherOptions options;
    std::unique_ptr<DescriptorIndex> index;
    int64_t last_use = 0;
  };
  int capacity_;
  int64_t clock_ = 0, hits_ = 0, misses_ = 0;
  std::vector<Entry> entries_;
};

// Builds an index with `options` and matches (convenience for one-shot matching).
std::vector<DescriptorMatch> MatchDescriptors(const cv::Mat& query, const cv::Mat& train,
                                              const MatcherOptions& options);

// Fraction of `reference` matches (query -> train) also present in `candidate`; 1 if empty.
double MatchRecall(const std::vector<DescriptorMatch>& reference,
                   const std::vector<DescriptorMatch>& candidate);

struct PlaneMatchOptions {
  double max_angle_deg = 5.0;  // between the transformed measurement normal and the landmark's
  double max_offset_m = 0.05;  // |d| difference in the map frame
  void Check() const;
};

struct IndexPair {
  int measurement = -1;
  int landmark = -1;
};

// One-to-one plane association under map_from_camera: pairs within both thresholds, greedily by
// normalised cost (angle / max_angle + offset / max_offset).
std::vector<IndexPair> MatchPlanes(const std::vector<PlaneMeasurement>& measurements,
                                   const std::vector<PlaneLandmark>& landmarks,
                                   const Rigid3& map_from_camera, const PlaneMatchOptions& options);

struct ProjectionMatchOptions {
  double radius_px = 15.0;     // search radius around the projected landmark, > 0
  double ratio = 0.9;          // ratio test among the candidates in the radius, (0, 1]
  double max_distance = 1e30;  // absolute L2 descriptor bound, > 0
  double min_depth_m = 0.05;   // landmarks closer than this (or behind) are not projected
  void Check() const;
};

// Prediction-based matching: projects the landmarks with the predicted pose and matches each
// frame point to the descriptor-nearest landmark within the radius (one-to-one per landmark).
// query = FrameFeatures::points index, train = LandmarkSet::points index.
// `views` (optional): more descriptors of the landmarks (rows of views->descriptors, row r
// belonging to LandmarkSet::points index views->owner[r]), e.g. from every keyframe that observed
// them; a landmark's distance is then its nearest descriptor's, and the ratio test is between
// landmarks.
struct ViewDescriptors {
  cv::Mat descriptors;     // CV_32F, one row per view
  std::vector<int> owner;  // per row: LandmarkSet::points index
};
std::vector<DescriptorMatch> MatchByProjection(const FrameFeatures& frame, const LandmarkSet& map,
                                               const Rigid3& map_from_camera,
                                               const Intrinsics& camera,
                                               const ProjectionMatchOptions& options,
                                               const ViewDescriptors* views = nullptr);

// The descriptors of a LandmarkSet's points together with their optional views: a landmark's
// distance to a query descriptor is that of the nearest of its descriptors (its row of
// map.descriptors and every view row it owns). Built once per map and pose search, so that
// MatchByProjection under many pose hypotheses does not regroup the views each time. Holds
// references: `map` and `views` must outlive it. Throws Error when the views do not fit the map.
class LandmarkDescriptors {
 public:
  explicit LandmarkDescriptors(const LandmarkSet& map, const ViewDescriptors* views = nullptr);
  LandmarkDescriptors(LandmarkSet&&, const ViewDescriptors* = nullptr) = delete;  // keeps a ref
  const LandmarkSet& map() const { return map_; }
  // Squared L2 distance from `query` (map().descriptors.cols floats) to landmark l's nearest
  // descriptor; l is a LandmarkSet::points index.
  float SquaredDistance(const float* query, int l) const {
    const int dim = map_.descriptors.cols;
    float d = SquaredL2(query, map_.descriptors.ptr<float>(l), dim);
    if (!rows_.empty()) {
      for (int r : rows_[static_cast<size_t>(l)])
        d = std::min(d, SquaredL2(query, views_->descriptors.ptr<float>(r), dim));
    }
    return d;
  }

 private:
  const LandmarkSet& map_;
  const ViewDescriptors* views_ = nullptr;
  std::vector<std::vector<int>> rows_;  // per landmark: its rows of views_->descriptors; empty
                                        // without views
};

// MatchByProjection against a prepared LandmarkDescriptors (same result as with its map and
// views).
std::vector<DescriptorMatch> MatchByProjection(const FrameFeatures& frame,
                                               const LandmarkDescriptors& landmarks,
                                               const Rigid3& map_from_camera,
                                               const Intrinsics& camera,
                                               const ProjectionMatchOptions& options);

}  // namespace jr
