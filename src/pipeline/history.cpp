#include "pipeline/history.h"

#include <algorithm>
#include <opencv2/core.hpp>

#include "core/rng.h"
#include "geometry/align.h"
#include "registration/matching.h"

namespace jr {

namespace {

// The indices of the pairs of `e` that static_from_objectmap maps within `tol` of each other.
std::vector<size_t> FittingPairs(const Rigid3& static_from_objectmap, const MotionEvidence& e,
                                 double tol) {
  std::vector<size_t> in;
  for (size_t i = 0; i < e.in_objectmap.size() && i < e.in_static.size(); ++i) {
    if ((static_from_objectmap * e.in_objectmap[i] - e.in_static[i]).norm() < tol) in.push_back(i);
  }
  return in;
}

}  // namespace

int PairsFitting(const Rigid3& static_from_objectmap, const MotionEvidence& e, double tol) {
  return static_cast<int>(FittingPairs(static_from_objectmap, e, tol).size());
}

HistoryRefit RefitBeforeMotion(const std::vector<HistoryPoint>& history, const Map& object_map,
                               const MotionEvidence& evidence, const Rigid3& prior,
                               const HistoryRefitOptions& opts) {
  HistoryRefit out;
  out.evidence =
      static_cast<int>(std::min(evidence.in_objectmap.size(), evidence.in_static.size()));
  std::vector<const MapPoint*> obj;
  for (const auto& [id, p] : object_map.points()) {
    if (!p.descriptor.empty()) obj.push_back(&p);
  }
  if (obj.size() < 2 || history.size() < 2) return out;
  std::vector<cv::Mat> query_rows, train_rows;
  for (const HistoryPoint& x : history) query_rows.push_back(x.descriptor);
  for (const MapPoint* p : obj) train_rows.push_back(p->descriptor);
  cv::Mat query, train;
  cv::vconcat(query_rows, query);
  cv::vconcat(train_rows, train);
  MatcherOptions mo;
  mo.method = MatcherOptions::Method::kExact;
  mo.ratio = 0.8;
  mo.mutual = true;
  MotionEvidence pairs;  // object map frame, static map frame
  std::vector<int> of;   // index into history of each pair
  for (const DescriptorMatch& m : MatchDescriptors(query, train, mo)) {
    pairs.in_objectmap.push_back(obj[static_cast<size_t>(m.train)]->p_in_map);
    pairs.in_static.push_back(history[static_cast<size_t>(m.query)].p_in_static);
    of.push_back(m.query);
  }
  out.pairs = static_cast<int>(of.size());
  const std::vector<Eigen::Vector3d>& a = pairs.in_objectmap;
  const std::vector<Eigen::Vector3d>& b = pairs.in_static;
  Rigid3 best = prior;
  int most = PairsFitting(prior, pairs, opts.tol);
  if (a.size() >= 3) {
    Rng rng(opts.seed);
    const uint64_t n = a.size();
    for (int it = 0; it < opts.samples; ++it) {
      const size_t i = rng.UniformInt(n), j = rng.UniformInt(n), k = rng.UniformInt(n);
      if (i == j || j == k || i == k) continue;
      const Alignment al = AlignUmeyama({a[i], a[j], a[k]}, {b[i], b[j], b[k]}, false);
      if (!al.success) continue;
      const int c = PairsFitting(al.b_from_a, pairs, opts.tol);
      if (c > most) most = c, best = al.b_from_a;
    }
  }
  for (double t : {opts.tol, opts.tol, 0.5 * opts.tol}) {
    const std::vector<size_t> in = FittingPairs(best, pairs, t);
    if (static_cast<int>(in.size()) < opts.min_inliers) break;
    std::vector<Eigen::Vector3d> ka, kb;
    for (size_t i : in) ka.push_back(a[i]), kb.push_back(b[i]);
    const Alignment al = AlignUmeyama(ka, kb, false);
    if (!al.success) break;
    best = al.b_from_a;
  }
  for (size_t i : FittingPairs(best, pairs, 0.5 * opts.tol)) out.inliers.push_back(of[i]);
  if (static_cast<int>(out.inliers.size()) < opts.min_inliers) return out;
  out.evidence_fitting = PairsFitting(best, evidence, opts.tol);
  if (out.evidence >= kMinGuardEvidence && 2 * out.evidence_fitting <= out.evidence) {
    out.rejected = true;
    return out;
  }
  out.static_from_objectmap = best;
  return out;
}

}  // namespace jr
