#include "registration/matching.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#include "core/distance.h"
#include "core/error.h"
#include "core/rng.h"

namespace jr {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<float> ToContiguous(const cv::Mat& m, const char* what) {
  JR_CHECK(m.empty() || m.type() == CV_32F, what, ": descriptors must be CV_32F, got type ",
           m.type());
  std::vector<float> out(static_cast<size_t>(m.rows) * m.cols);
  for (int r = 0; r < m.rows; ++r)
    std::copy(m.ptr<float>(r), m.ptr<float>(r) + m.cols, &out[r * static_cast<size_t>(m.cols)]);
  return out;
}

struct TwoBest {
  int best = -1;
  float d1 = kInf, d2 = kInf;  // squared distances
  void Offer(int idx, float d) {
    if (d < d1) {
      d2 = d1;
      d1 = d;
      best = idx;
    } else if (d < d2) {
      d2 = d;
    }
  }
};

bool PassesRatio(const TwoBest& tb, double ratio, double max_distance) {
  if (tb.best < 0) return false;
  if (static_cast<double>(tb.d1) > max_distance * max_distance) return false;
  if (ratio >= 1.0 || !std::isfinite(tb.d2)) return true;
  return static_cast<double>(tb.d1) < ratio * ratio * static_cast<double>(tb.d2);
}

}  // namespace

void MatcherOptions::Check() const {
  JR_CHECK(ratio > 0.0 && ratio <= 1.0, "MatcherOptions.ratio must be in (0, 1], got ", ratio);
  JR_CHECK(max_distance > 0.0, "MatcherOptions.max_distance must be > 0, got ", max_distance);
  JR_CHECK(ivf_lists >= 0, "MatcherOptions.ivf_lists must be >= 0, got ", ivf_lists);
  JR_CHECK(ivf_probes >= 1, "MatcherOptions.ivf_probes must be >= 1, got ", ivf_probes);
  JR_CHECK(kmeans_iterations >= 1, "MatcherOptions.kmeans_iterations must be >= 1, got ",
           kmeans_iterations);
  JR_CHECK(kmeans_sample >= 1, "MatcherOptions.kmeans_sample must be >= 1, got ", kmeans_sample);
  JR_CHECK(exact_below >= 0, "MatcherOptions.exact_below must be >= 0, got ", exact_below);
}

DescriptorIndex::DescriptorIndex(const cv::Mat& train, const MatcherOptions& options)
    : options_(options), rows_(train.rows), dim_(train.cols) {
  options_.Check();
  data_ = ToContiguous(train, "DescriptorIndex train");
  if (options_.method == MatcherOptions::Method::kExact || rows_ < options_.exact_below ||
      rows_ < 2)
    return;

  const int lists = std::clamp(
      options_.ivf_lists > 0 ? options_.ivf_lists : static_cast<int>(std::lround(std::sqrt(rows_))),
      1, rows_);
  // k-means on a seeded sample of the rows.
  Rng rng(options_.seed);
  std::vector<int> order(rows_);
  std::iota(order.begin(), order.end(), 0);
  const int sample = std::max(lists, std::min(rows_, options_.kmeans_sample));
  for (int i = 0; i < sample; ++i) std::swap(order[i], order[i + rng.UniformInt(rows_ - i)]);
  const size_t d = dim_;
  centroids_.assign(lists * d, 0.f);
  for (int c = 0; c < lists; ++c) std::copy_n(&data_[order[c] * d], d, &centroids_[c * d]);
  std::vector<int> assign(sample, 0);
  std::vector<double> sums(lists * d);
  std::vector<int> counts(lists);
  for (int it = 0; it < options_.kmeans_iterations; ++it) {
    std::fill(sums.begin(), sums.end(), 0.0);
    std::fill(counts.begin(), counts.end(), 0);
    for (int s = 0; s < sample; ++s) {
      const float* x = &data_[order[s] * d];
      TwoBest tb;
      for (int c = 0; c < lists; ++c) tb.Offer(c, SquaredL2(x, &centroids_[c * d], dim_));
      assign[s] = tb.best;
      ++counts[tb.best];
      for (size_t k = 0; k < d; ++k) sums[tb.best * d + k] += x[k];
    }
    for (int c = 0; c < lists; ++c) {
      if (counts[c] == 0) {  // re-seed an empty cell with a random sample row
        std::copy_n(&data_[order[rng.UniformInt(sample)] * d], d, &centroids_[c * d]);
        continue;
      }
      for (size_t k = 0; k < d; ++k)
        centroids_[c * d + k] = static_cast<float>(sums[c * d + k] / counts[c]);
    }
  }
  // Assign every row to its nearest centroid and store the rows list by list.
  std::vector<int> cell(rows_);
  std::vector<int> sizes(lists, 0);
  for (int r = 0; r < rows_; ++r) {
    TwoBest tb;
    for (int c = 0; c < lists; ++c) tb.Offer(c, SquaredL2(&data_[r * d], &centroids_[c * d], dim_));
    cell[r] = tb.best;
    ++sizes[tb.best];
  }
  list_offsets_.assign(lists + 1, 0);
  for (int c = 0; c < lists; ++c) list_offsets_[c + 1] = list_offsets_[c] + sizes[c];
  std::vector<int> fill(list_offsets_.begin(), list_offsets_.end() - 1);
  std::vector<float> reordered(data_.size());
  original_row_.assign(rows_, -1);
  for (int r = 0; r < rows_; ++r) {
    const int pos = fill[cell[r]]++;
    original_row_[pos] = r;
    std::copy_n(&data_[r * d], d, &reordered[pos * d]);
  }
  data_.swap(reordered);
}

std::vector<DescriptorMatch> DescriptorIndex::Match(const cv::Mat& query) const {
  std::vector<DescriptorMatch> out;
  if (query.empty() || rows_ == 0) return out;
  JR_CHECK(query.cols == dim_, "DescriptorIndex::Match: query has ", query.cols,
           " columns, the index ", dim_);
  const std::vector<float> q = ToContiguous(query, "DescriptorIndex query");
  const size_t d = dim_;
  std::vector<TwoBest> best(query.rows);
  // For the mutual check: nearest query of every train row (exact) or of every matched row.
  std::vector<float> train_best_d(rows_, kInf);
  std::vector<int> train_best_q(rows_, -1);

  if (!approximate()) {
    // Blocks of queries share each train row while it is in L1: the train set (MBs) is streamed
    // once per block instead of once per query.
    constexpr int kBlock = 8;
    for (int i0 = 0; i0 < query.rows; i0 += kBlock) {
      const int i1 = std::min(query.rows, i0 + kBlock);
      for (int r = 0; r < rows_; ++r) {
        const float* tr = &data_[r * d];
        for (int i = i0; i < i1; ++i) {
          const float dist = SquaredL2(&q[i * d], tr, dim_);
          best[i].Offer(r, dist);
          if (dist < train_best_d[r]) {
            train_best_d[r] = dist;
            train_best_q[r] = i;
          }
        }
      }
    }
  } else {
    const int lists = static_cast<int>(list_offsets_.size()) - 1;
    const int probes = std::min(options_.ivf_probes, lists);
    std::vector<std::pair<float, int>> cells(lists);
    std::vector<int> probe(static_cast<size_t>(query.rows) * probes);
    for (int i = 0; i < query.rows; ++i) {
      const float* qi = &q[i * d];
      for (int c = 0; c < lists; ++c) cells[c] = {SquaredL2(qi, &centroids_[c * d], dim_), c};
      std::partial_sort(cells.begin(), cells.begin() + probes, cells.end());
      for (int p = 0; p < probes; ++p) probe[i * probes + p] = cells[p].second;
    }
    // Queries sharing their nearest cell are scanned together so that its list stays in cache;
    // the order does not change any query's result.
    std::vector<int> order(query.rows);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return probe[a * probes] < probe[b * probes]; });
    for (int i : order) {
      const float* qi = &q[i * d];
      TwoBest tb;
      for (int p = 0; p < probes; ++p) {
        const int c = probe[i * probes + p];
        for (int pos = list_offsets_[c]; pos < list_offsets_[c + 1]; ++pos)
          tb.Offer(original_row_[pos], SquaredL2(qi, &data_[pos * d], dim_));
      }
      best[i] = tb;
    }
    // Approximate mutual check = one-to-one: each landmark keeps its closest query.
    for (int i = 0; i < query.rows; ++i) {
      const TwoBest& tb = best[i];
      if (tb.best >= 0 && tb.d1 < train_best_d[tb.best]) {
        train_best_d[tb.best] = tb.d1;
        train_best_q[tb.best] = i;
      }
    }
  }
  for (int i = 0; i < query.rows; ++i) {
    if (!PassesRatio(best[i], options_.ratio, options_.max_distance)) continue;
    if (options_.mutual && train_best_q[best[i].best] != i) continue;
    out.push_back({i, best[i].best, std::sqrt(best[i].d1)});
  }
  return out;
}

bool SameMatcher(const MatcherOptions& a, const MatcherOptions& b) {
  return a.method == b.method && a.ratio == b.ratio && a.mutual == b.mutual &&
         a.max_distance == b.max_distance && a.ivf_lists == b.ivf_lists &&
         a.ivf_probes == b.ivf_probes && a.kmeans_iterations == b.kmeans_iterations &&
         a.kmeans_sample == b.kmeans_sample && a.exact_below == b.exact_below && a.seed == b.seed;
}

namespace {
bool SameRows(const cv::Mat& a, const cv::Mat& b) {
  if (a.rows != b.rows || a.cols != b.cols || a.type() != b.type()) return false;
  const size_t row_bytes = static_cast<size_t>(a.cols) * a.elemSize();
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), row_bytes) != 0) return false;
  }
  return true;
}
}  // namespace

const DescriptorIndex& DescriptorIndexCache::Get(const cv::Mat& train,
                                                 const MatcherOptions& options) {
  ++clock_;
  for (Entry& e : entries_) {
    if (SameMatcher(e.options, options) && SameRows(e.train, train)) {
      e.last_use = clock_;
      ++hits_;
      return *e.index;
    }
  }
  ++misses_;
  Entry fresh;
  fresh.index = std::make_unique<DescriptorIndex>(train, options);  // checks type and options
  fresh.train = train.clone();
  fresh.options = options;
  fresh.last_use = clock_;
  if (static_cast<int>(entries_.size()) >= std::max(1, capacity_)) {
    auto oldest =
        std::min_element(entries_.begin(), entries_.end(),
                         [](const Entry& a, const Entry& b) { return a.last_use < b.last_use; });
    *oldest = std::move(fresh);
    return *oldest->index;
  }
  entries_.push_back(std::move(fresh));
  return *entries_.back().index;
}

std::vector<DescriptorMatch> MatchDescriptors(const cv::Mat& query, const cv::Mat& train,
                                              const MatcherOptions& options) {
  return DescriptorIndex(train, options).Match(query);
}

double MatchRecall(const std::vector<DescriptorMatch>& reference,
                   const std::vector<DescriptorMatch>& candidate) {
  if (reference.empty()) return 1.0;
  std::vector<std::pair<int, int>> c;
  c.reserve(candidate.size());
  for (const auto& m : candidate) c.emplace_back(m.query, m.train);
  std::sort(c.begin(), c.end());
  size_t found = 0;
  for (const auto& m : reference)
    found += std::binary_search(c.begin(), c.end(), std::make_pair(m.query, m.train));
  return static_cast<double>(found) / static_cast<double>(reference.size());
}

void PlaneMatchOptions::Check() const {
  JR_CHECK(max_angle_deg > 0.0 && max_angle_deg <= 180.0,
           "PlaneMatchOptions.max_angle_deg must be in (0, 180], got ", max_angle_deg);
  JR_CHECK(max_offset_m > 0.0, "PlaneMatchOptions.max_offset_m must be > 0, got ", max_offset_m);
}

std::vector<IndexPair> MatchPlanes(const std::vector<PlaneMeasurement>& measurements,
                                   const std::vector<PlaneLandmark>& landmarks,
                                   const Rigid3& map_from_camera,
                                   const PlaneMatchOptions& options) {
  options.Check();
  const double cos_max = std::cos(options.max_angle_deg * M_PI / 180.0);
  const Eigen::Matrix3d R = map_from_camera.R();
  struct Cand {
    double cost;
    int m, l;
  };
  std::vector<Cand> cands;
  for (int m = 0; m < static_cast<int>(measurements.size()); ++m) {
    const Eigen::Vector3d n = R * measurements[m].normal;
    const double d = measurements[m].d - n.dot(map_from_camera.translation);
    for (int l = 0; l < static_cast<int>(landmarks.size()); ++l) {
      const double c = std::clamp(n.dot(landmarks[l].normal), -1.0, 1.0);
      const double off = std::abs(d - landmarks[l].d);
      if (c < cos_max || off > options.max_offset_m) continue;
      const double angle_deg = std::acos(c) * 180.0 / M_PI;
      cands.push_back({angle_deg / options.max_angle_deg + off / options.max_offset_m, m, l});
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
    return a.cost != b.cost ? a.cost < b.cost : (a.m != b.m ? a.m < b.m : a.l < b.l);
  });
  std::vector<char> used_m(measurements.size(), 0), used_l(landmarks.size(), 0);
  std::vector<IndexPair> out;
  for (const Cand& c : cands) {
    if (used_m[c.m] || used_l[c.l]) continue;
    used_m[c.m] = used_l[c.l] = 1;
    out.push_back({c.m, c.l});
  }
  std::sort(out.begin(), out.end(),
            [](const IndexPair& a, const IndexPair& b) { return a.measurement < b.measurement; });
  return out;
}

void ProjectionMatchOptions::Check() const {
  JR_CHECK(radius_px > 0.0, "ProjectionMatchOptions.radius_px must be > 0, got ", radius_px);
  JR_CHECK(ratio > 0.0 && ratio <= 1.0, "ProjectionMatchOptions.ratio must be in (0, 1], got ",
           ratio);
  JR_CHECK(max_distance > 0.0, "ProjectionMatchOptions.max_distance must be > 0, got ",
           max_distance);
  JR_CHECK(min_depth_m > 0.0, "ProjectionMatchOptions.min_depth_m must be > 0, got ", min_depth_m);
}

LandmarkDescriptors::LandmarkDescriptors(const LandmarkSet& map, const ViewDescriptors* views)
    : map_(map), views_(views) {
  if (!views || views->owner.empty()) return;
  const int dim = map.descriptors.cols;
  JR_CHECK(views->descriptors.rows == static_cast<int>(views->owner.size()) &&
               views->descriptors.cols == dim && views->descriptors.type() == CV_32F,
           "LandmarkDescriptors: view descriptors must be CV_32F, one row per owner, ", dim,
           " columns (got ", views->descriptors.rows, "x", views->descriptors.cols, " for ",
           views->owner.size(), " owners)");
  rows_.resize(map.points.size());
  for (int r = 0; r < static_cast<int>(views->owner.size()); ++r) {
    const int l = views->owner[static_cast<size_t>(r)];
    JR_CHECK(l >= 0 && l < static_cast<int>(map.points.size()), "LandmarkDescriptors: view owner ",
             l, " out of range");
    rows_[static_cast<size_t>(l)].push_back(r);
  }
}

std::vector<DescriptorMatch> MatchByProjection(const FrameFeatures& frame, const LandmarkSet& map,
                                               const Rigid3& map_from_camera,
                                               const Intrinsics& camera,
                                               const ProjectionMatchOptions& options,
                                               const ViewDescriptors* views) {
  return MatchByProjection(frame, LandmarkDescriptors(map, views), map_from_camera, camera,
                           options);
}

std::vector<DescriptorMatch> MatchByProjection(const FrameFeatures& frame,
                                               const LandmarkDescriptors& landmarks,
                                               const Rigid3& map_from_camera,
                                               const Intrinsics& camera,
                                               const ProjectionMatchOptions& options) {
  options.Check();
  const LandmarkSet& map = landmarks.map();
  std::vector<DescriptorMatch> out;
  if (frame.points.empty() || map.points.empty()) return out;
  JR_CHECK(frame.descriptors.rows == static_cast<int>(frame.points.size()) &&
               map.descriptors.rows == static_cast<int>(map.points.size()) &&
               frame.descriptors.cols == map.descriptors.cols,
           "MatchByProjection: descriptor rows/columns do not match the points (frame ",
           frame.descriptors.rows, "x", frame.descriptors.cols, " for ", frame.points.size(),
           " points, map ", map.descriptors.rows, "x", map.descriptors.cols, " for ",
           map.points.size(), ")");
  JR_CHECK(frame.descriptors.type() == CV_32F && map.descriptors.type() == CV_32F,
           "MatchByProjection: descriptors must be CV_32F");
  const Rigid3 camera_from_map = map_from_camera.Inverse();
  // Bucket the projected landmarks in a grid of radius-sized cells.
  const double cell = options.radius_px;
  const int gw = static_cast<int>(std::ceil((camera.width + 2 * cell) / cell)) + 1;
  const int gh = static_cast<int>(std::ceil((camera.height + 2 * cell) / cell)) + 1;
  std::vector<std::vector<int>> grid(static_cast<size_t>(gw) * gh);
  std::vector<Eigen::Vector2d> uv(map.points.size());
  auto cell_of = [&](double u, double v, int* cx, int* cy) {
    *cx = static_cast<int>(std::floor((u + cell) / cell));
    *cy = static_cast<int>(std::floor((v + cell) / cell));
  };
  for (int l = 0; l < static_cast<int>(map.points.size()); ++l) {
    const Eigen::Vector3d p = camera_from_map * map.points[l].p_in_map;
    if (p.z() < options.min_depth_m) continue;
    uv[l] = camera.Project(p);
    if (uv[l].x() < -cell || uv[l].y() < -cell || uv[l].x() > camera.width + cell ||
        uv[l].y() > camera.height + cell)
      continue;
    int cx, cy;
    cell_of(uv[l].x(), uv[l].y(), &cx, &cy);
    grid[cy * gw + cx].push_back(l);
  }
  const double r2 = options.radius_px * options.radius_px;
  std::vector<DescriptorMatch> cand;
  for (int m = 0; m < static_cast<int>(frame.points.size()); ++m) {
    const Eigen::Vector2d& x = frame.points[m].uv;
    int cx, cy;
    cell_of(x.x(), x.y(), &cx, &cy);
    TwoBest tb;
    for (int gy = std::max(0, cy - 1); gy <= std::min(gh - 1, cy + 1); ++gy)
      for (int gx = std::max(0, cx - 1); gx <= std::min(gw - 1, cx + 1); ++gx)
        for (int l : grid[gy * gw + gx]) {
          if ((uv[l] - x).squaredNorm() > r2) continue;
          tb.Offer(l, landmarks.SquaredDistance(frame.descriptors.ptr<float>(m), l));
        }
    if (PassesRatio(tb, options.ratio, options.max_distance))
      cand.push_back({m, tb.best, std::sqrt(tb.d1)});
  }
  // One-to-one: a landmark keeps its closest measurement.
  std::vector<int> owner(map.points.size(), -1);
  for (int i = 0; i < static_cast<int>(cand.size()); ++i) {
    int& o = owner[cand[i].train];
    if (o < 0 || cand[i].distance < cand[o].distance) o = i;
  }
  for (int i = 0; i < static_cast<int>(cand.size()); ++i)
    if (owner[cand[i].train] == i) out.push_back(cand[i]);
  return out;
}

}  // namespace jr
