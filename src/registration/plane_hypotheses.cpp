#include "registration/plane_hypotheses.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"

namespace jr {
namespace {

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// The largest `max_frame_planes` of `candidates` (distinct, by pixel count, ties by index).
std::vector<int> LargestCandidates(const std::vector<PlaneMeasurement>& planes,
                                   const std::vector<int>& candidates, int max_frame_planes) {
  std::vector<int> fp;
  for (int c : candidates) {
    JR_CHECK(c >= 0 && c < static_cast<int>(planes.size()), "plane hypotheses: candidate ", c,
             " out of range");
    fp.push_back(c);
  }
  // Largest first (ties by index): deterministic, and the small planes are the noisy ones.
  std::sort(fp.begin(), fp.end(), [&](int a, int b) {
    const int pa = planes[static_cast<size_t>(a)].pixel_count;
    const int pb = planes[static_cast<size_t>(b)].pixel_count;
    return pa != pb ? pa > pb : a < b;
  });
  fp.erase(std::unique(fp.begin(), fp.end()), fp.end());
  if (static_cast<int>(fp.size()) > max_frame_planes) fp.resize(max_frame_planes);
  return fp;
}

}  // namespace

void PlaneHypothesisOptions::Check() const {
  JR_CHECK(max_angle_mismatch_deg > 0, "plane hypotheses: max_angle_mismatch_deg must be > 0");
  JR_CHECK(max_centroid_distance_m > 0, "plane hypotheses: max_centroid_distance_m must be > 0");
  JR_CHECK(max_behind_tolerance_m >= 0, "plane hypotheses: max_behind_tolerance_m must be >= 0");
  JR_CHECK(max_frame_planes >= 3, "plane hypotheses: max_frame_planes must be >= 3");
  JR_CHECK(max_hypotheses >= 1, "plane hypotheses: max_hypotheses must be >= 1");
  JR_CHECK(distinct_translation_m > 0, "plane hypotheses: distinct_translation_m must be > 0");
  JR_CHECK(distinct_rotation_deg > 0, "plane hypotheses: distinct_rotation_deg must be > 0");
  degeneracy.Check();
}

bool CentroidFitsFace(const PlaneMeasurement& plane, const Eigen::Vector3d& centre_in_camera,
                      const PlaneHypothesisOptions& options) {
  return plane.normal.dot(centre_in_camera) + plane.d <= options.max_behind_tolerance_m &&
         (centre_in_camera - plane.centroid).norm() <= options.max_centroid_distance_m;
}

std::vector<PlaneHypothesis> PlaneTripletHypotheses(const std::vector<PlaneMeasurement>& planes,
                                                    const std::vector<int>& candidates,
                                                    const std::vector<PlaneLandmark>& landmarks,
                                                    const Eigen::Vector3d& map_centroid,
                                                    const PlaneHypothesisOptions& o) {
  o.Check();
  const std::vector<int> fp = LargestCandidates(planes, candidates, o.max_frame_planes);
  const int nf = static_cast<int>(fp.size());
  const int nl = static_cast<int>(landmarks.size());
  std::vector<PlaneHypothesis> all;
  if (nf < 3 || nl < 3) return all;

  auto fn = [&](int i) -> const PlaneMeasurement& { return planes[static_cast<size_t>(fp[i])]; };
  std::vector<double> fa(static_cast<size_t>(nf * nf)), la(static_cast<size_t>(nl * nl));
  for (int i = 0; i < nf; ++i)
    for (int j = 0; j < nf; ++j) fa[i * nf + j] = AngleDeg(fn(i).normal, fn(j).normal);
  for (int i = 0; i < nl; ++i)
    for (int j = 0; j < nl; ++j)
      la[i * nl + j] = AngleDeg(landmarks[i].normal, landmarks[j].normal);
  auto agree = [&](int f0, int f1, int l0, int l1) {
    return std::abs(fa[f0 * nf + f1] - la[l0 * nl + l1]) <= o.max_angle_mismatch_deg;
  };

  for (int a = 0; a < nf; ++a) {
    for (int b = a + 1; b < nf; ++b) {
      for (int c = b + 1; c < nf; ++c) {
        const int f[3] = {a, b, c};
        for (int i = 0; i < nl; ++i) {
          for (int j = 0; j < nl; ++j) {
            if (j == i || !agree(a, b, i, j)) continue;
            for (int k = 0; k < nl; ++k) {
              if (k == i || k == j || !agree(a, c, i, k) || !agree(b, c, j, k)) continue;
              const int l[3] = {i, j, k};
              Plane3 pc[3], pm[3];
              for (int q = 0; q < 3; ++q) {
                pc[q] = {fn(f[q]).normal, fn(f[q]).d};
                pm[q] = {landmarks[static_cast<size_t>(l[q])].normal,
                         landmarks[static_cast<size_t>(l[q])].d};
              }
              const std::optional<Rigid3> T = Solve3Planes(pc, pm, o.degeneracy);
              if (!T) continue;
              double worst_angle = 0.0;
              for (int q = 0; q < 3; ++q) {
                worst_angle =
                    std::max(worst_angle, AngleDeg(T->rotation * pc[q].normal, pm[q].normal));
              }
              if (worst_angle > o.max_angle_mismatch_deg) continue;        // mirrored triple
              const Eigen::Vector3d centre = T->Inverse() * map_centroid;  // in the camera
              double worst_distance = 0.0;
              bool ok = true;
              for (int q = 0; q < 3 && ok; ++q) {
                const PlaneMeasurement& m = fn(f[q]);
                ok = CentroidFitsFace(m, centre, o);
                worst_distance = std::max(worst_distance, (centre - m.centroid).norm());
              }
              if (!ok) continue;
              PlaneHypothesis h;
              h.map_from_camera = *T;
              h.cost = worst_angle / o.max_angle_mismatch_deg +
                       worst_distance / o.max_centroid_distance_m;
              for (int q = 0; q < 3; ++q) {
                h.frame_planes[q] = fp[f[q]];
                h.landmarks[q] = l[q];
              }
              all.push_back(h);
            }
          }
        }
      }
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const PlaneHypothesis& x, const PlaneHypothesis& y) {
    return x.cost < y.cost;
  });
  std::vector<PlaneHypothesis> out;
  for (const PlaneHypothesis& h : all) {
    bool dup = false;
    for (const PlaneHypothesis& g : out) {
      const Rigid3 d = g.map_from_camera.Inverse() * h.map_from_camera;
      dup = d.translation.norm() < o.distinct_translation_m &&
            RotationAngle(d) * 180.0 / M_PI < o.distinct_rotation_deg;
      if (dup) break;
    }
    if (!dup) out.push_back(h);
    if (static_cast<int>(out.size()) >= o.max_hypotheses) break;
  }
  return out;
}

std::vector<PlanePair> PlanePairCandidates(const std::vector<PlaneMeasurement>& planes,
                                           const std::vector<int>& candidates,
                                           const std::vector<PlaneLandmark>& landmarks,
                                           const PlaneHypothesisOptions& o, int max_pairs) {
  o.Check();
  JR_CHECK(max_pairs >= 1, "plane pairs: max_pairs must be >= 1");
  const std::vector<int> fp = LargestCandidates(planes, candidates, o.max_frame_planes);
  const int nf = static_cast<int>(fp.size());
  const int nl = static_cast<int>(landmarks.size());
  struct Scored {
    PlanePair pair;
    int smaller_pixels;
  };
  std::vector<Scored> all;
  // Near-parallel normals leave the rotation about them free: the degeneracy bound of the
  // solvers (DegeneracyOptions), as an angle.
  const double min_angle = o.degeneracy.min_plane_angle_deg;
  auto not_parallel = [&](double angle) {
    return angle >= min_angle && angle <= 180.0 - min_angle;
  };
  for (int a = 0; a < nf; ++a) {
    for (int b = a + 1; b < nf; ++b) {
      const PlaneMeasurement& pa = planes[static_cast<size_t>(fp[a])];
      const PlaneMeasurement& pb = planes[static_cast<size_t>(fp[b])];
      const double fangle = AngleDeg(pa.normal, pb.normal);
      if (!not_parallel(fangle)) continue;
      // Both faces of one object: each centroid within max_centroid_distance_m of its centre.
      if ((pa.centroid - pb.centroid).norm() > 2.0 * o.max_centroid_distance_m) continue;
      for (int i = 0; i < nl; ++i) {
        for (int j = 0; j < nl; ++j) {
          if (j == i) continue;
          const double langle = AngleDeg(landmarks[static_cast<size_t>(i)].normal,
                                         landmarks[static_cast<size_t>(j)].normal);
          const double mismatch = std::abs(fangle - langle);
          if (!not_parallel(langle) || mismatch > o.max_angle_mismatch_deg) continue;
          Scored s;
          s.pair.frame_planes = {fp[a], fp[b]};
          s.pair.landmarks = {i, j};
          s.pair.angle_mismatch_deg = mismatch;
          s.smaller_pixels = std::min(pa.pixel_count, pb.pixel_count);
          all.push_back(s);
        }
      }
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const Scored& x, const Scored& y) {
    if (x.smaller_pixels != y.smaller_pixels) return x.smaller_pixels > y.smaller_pixels;
    return x.pair.angle_mismatch_deg < y.pair.angle_mismatch_deg;
  });
  std::vector<PlanePair> out;
  for (const Scored& s : all) {
    if (static_cast<int>(out.size()) >= max_pairs) break;
    out.push_back(s.pair);
  }
  return out;
}

}  // namespace jr
