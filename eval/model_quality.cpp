#include "eval/model_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/error.h"
#include "core/rng.h"

namespace jr::eval {

void ModelQualityOptions::Check() const {
  JR_CHECK(radius_m > 0, "model quality: radius_m must be > 0, got ", radius_m);
  JR_CHECK(sample_spacing_m > 0, "model quality: sample_spacing_m must be > 0");
  JR_CHECK(max_samples >= 100, "model quality: max_samples must be >= 100");
  JR_CHECK(max_model_points >= 100, "model quality: max_model_points must be >= 100");
  JR_CHECK(visibility_frames >= 1, "model quality: visibility_frames must be >= 1");
  JR_CHECK(visibility_tolerance_m > 0, "model quality: visibility_tolerance_m must be > 0");
}

std::vector<SurfaceSample> SampleMeshSurface(const Mesh& mesh, const ModelQualityOptions& o) {
  o.Check();
  std::vector<double> cum;
  cum.reserve(mesh.faces.size());
  double total = 0.0;
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    JR_CHECK(f.minCoeff() >= 0 && f.maxCoeff() < nv, "model quality: face index out of range");
    const auto& a = mesh.vertices[static_cast<size_t>(f[0])];
    const auto& b = mesh.vertices[static_cast<size_t>(f[1])];
    const auto& c = mesh.vertices[static_cast<size_t>(f[2])];
    total += 0.5 * static_cast<double>((b - a).cross(c - a).norm());
    cum.push_back(total);
  }
  std::vector<SurfaceSample> out;
  if (total <= 0) return out;
  const double wanted = total / (o.sample_spacing_m * o.sample_spacing_m);
  const size_t n = static_cast<size_t>(std::clamp(wanted, 100.0, double(o.max_samples)));
  Rng rng(o.seed);
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    const double r = rng.Uniform() * total;
    const size_t t =
        std::min(cum.size() - 1,
                 static_cast<size_t>(std::lower_bound(cum.begin(), cum.end(), r) - cum.begin()));
    const auto& f = mesh.faces[t];
    const Eigen::Vector3f a = mesh.vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3f b = mesh.vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3f c = mesh.vertices[static_cast<size_t>(f[2])];
    double s = rng.Uniform(), u = rng.Uniform();
    if (s + u > 1) {  // fold the square onto the triangle: uniform over its area
      s = 1 - s;
      u = 1 - u;
    }
    SurfaceSample smp;
    smp.p_in_object = a + float(s) * (b - a) + float(u) * (c - a);
    const Eigen::Vector3f nrm = (b - a).cross(c - a);
    smp.normal = nrm.norm() > 0 ? nrm.normalized() : Eigen::Vector3f::UnitZ();
    out.push_back(smp);
  }
  return out;
}

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3f ClosestOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                  const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const float denom = va + vb + vc;
  if (std::abs(denom) < 1e-30f) return a;  // degenerate triangle
  const float v = vb / denom, w = vc / denom;
  return a + ab * v + ac * w;
}

}  // namespace

MeshDistance::MeshDistance(const Mesh& mesh) {
  JR_CHECK(!mesh.faces.empty(), "model quality: the ground-truth mesh has no faces");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    JR_CHECK(f.minCoeff() >= 0 && f.maxCoeff() < nv, "model quality: face index out of range");
    a_.push_back(mesh.vertices[static_cast<size_t>(f[0])]);
    b_.push_back(mesh.vertices[static_cast<size_t>(f[1])]);
    c_.push_back(mesh.vertices[static_cast<size_t>(f[2])]);
  }
  lo_ = mesh.BoundsMin();
  hi_ = mesh.BoundsMax();
  const float extent = std::max(1e-4f, (hi_ - lo_).maxCoeff());
  // About 40 cells along the longest side, never finer than 2 mm.
  cell_ = std::max(0.002f, extent / 40.f);
  for (int k = 0; k < 3; ++k)
    dims_[k] = std::max(1, static_cast<int>(std::ceil((hi_[k] - lo_[k]) / cell_)) + 1);
  cells_.resize(static_cast<size_t>(dims_.x()) * dims_.y() * dims_.z());
  auto cell_of = [&](const Eigen::Vector3f& p) {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<int>(std::floor((p[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
    return c;
  };
  for (size_t t = 0; t < a_.size(); ++t) {
    const Eigen::Vector3i c0 = cell_of(a_[t].cwiseMin(b_[t]).cwiseMin(c_[t]));
    const Eigen::Vector3i c1 = cell_of(a_[t].cwiseMax(b_[t]).cwiseMax(c_[t]));
    for (int z = c0.z(); z <= c1.z(); ++z)
      for (int y = c0.y(); y <= c1.y(); ++y)
        for (int x = c0.x(); x <= c1.x(); ++x)
          cells_[(static_cast<size_t>(z) * dims_.y() + y) * dims_.x() + x].push_back(
              static_cast<int>(t));
  }
}

double MeshDistance::Distance(const Eigen::Vector3f& p) const {
  // Search shells of cells around the cell of p's projection q onto the grid box; a triangle not
  // met in shells <= r lies >= r cells from q, hence >= sqrt(|p-q|^2 + (r cell)^2) from p.
  const Eigen::Vector3f q = p.cwiseMax(lo_).cwiseMin(hi_);
  const float d0sq = (p - q).squaredNorm();
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k)
    c[k] = std::clamp(static_cast<int>(std::floor((q[k] - lo_[k]) / cell_)), 0, dims_[k] - 1);
  float best_sq = std::numeric_limits<float>::infinity();
  const int max_r = dims_.maxCoeff();
  for (int r = 0; r <= max_r; ++r) {
    for (int z = c.z() - r; z <= c.z() + r; ++z) {
      if (z < 0 || z >= dims_.z()) continue;
      for (int y = c.y() - r; y <= c.y() + r; ++y) {
        if (y < 0 || y >= dims_.y()) continue;
        for (int x = c.x() - r; x <= c.x() + r; ++x) {
          if (x < 0 || x >= dims_.x()) continue;
          const bool shell =
              std::abs(z - c.z()) == r || std::abs(y - c.y()) == r || std::abs(x - c.x()) == r;
          if (!shell) continue;
          for (int t : cells_[(static_cast<size_t>(z) * dims_.y() + y) * dims_.x() + x]) {
            const size_t ti = static_cast<size_t>(t);
            best_sq =
                std::min(best_sq, (ClosestOnTriangle(p, a_[ti], b_[ti], c_[ti]) - p).squaredNorm());
          }
        }
      }
    }
    const float bound = static_cast<float>(r) * cell_;
    if (best_sq <= d0sq + bound * bound) break;
  }
  return std::sqrt(static_cast<double>(best_sq));
}

std::vector<bool> VisibleSamples(const std::vector<SurfaceSample>& samples, const Sequence& seq,
                                 const GroundTruth& gt, int instance_id,
                                 const ModelQualityOptions& o) {
  o.Check();
  std::vector<bool> seen(samples.size(), false);
  const auto it = gt.world_from_object.find(instance_id);
  if (it == gt.world_from_object.end()) return seen;
  const Intrinsics& K = seq.info().intrinsics;
  std::vector<int> frames;
  for (int f = 0; f < seq.NumFrames(); ++f) {
    const size_t fi = static_cast<size_t>(f);
    if (fi < gt.world_from_camera.size() && gt.world_from_camera[fi] && fi < it->second.size() &&
        it->second[fi] && fi < gt.mask_paths.size() && !gt.mask_paths[fi].empty())
      frames.push_back(f);
  }
  const size_t n = frames.size(), want = static_cast<size_t>(o.visibility_frames);
  for (size_t k = 0; k < std::min(n, want); ++k) {
    const int f = frames[(n <= want || want == 1) ? k : k * (n - 1) / (want - 1)];
    const size_t fi = static_cast<size_t>(f);
    const Rigid3 camera_from_object = gt.world_from_camera[fi]->Inverse() * *it->second[fi];
    const cv::Mat mask = gt.LoadMask(f, K);
    const cv::Mat depth = seq.Load(f).depth;
    const Eigen::Matrix3f R = camera_from_object.R().cast<float>();
    const Eigen::Vector3f t = camera_from_object.translation.cast<float>();
    for (size_t i = 0; i < samples.size(); ++i) {
      if (seen[i]) continue;
      const Eigen::Vector3f pc = R * samples[i].p_in_object + t;
      if (pc.z() <= 0.01f) continue;
      const int u = static_cast<int>(std::lround(K.fx * pc.x() / pc.z() + K.cx));
      const int v = static_cast<int>(std::lround(K.fy * pc.y() / pc.z() + K.cy));
      if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
      if (mask.at<uint16_t>(v, u) != instance_id) continue;
      const float z = depth.at<float>(v, u);
      // Depth noise grows with Z^2; a sample behind the visible surface fails this test.
      const double tol = std::max(o.visibility_tolerance_m, 3.0 * DepthSigma(pc.z()));
      if (z > 0 && std::abs(z - pc.z()) <= tol) seen[i] = true;
    }
  }
  return seen;
}

ModelQuality ScoreModel(const std::vector<Eigen::Vector3f>& pts, const Mesh& gt_mesh,
                        const std::vector<SurfaceSample>& samples, const std::vector<bool>& visible,
                        const ModelQualityOptions& o) {
  o.Check();
  ModelQuality q;
  q.model_points = static_cast<long long>(pts.size());
  q.surface_samples = static_cast<long long>(samples.size());
  if (pts.empty()) {
    q.reason = "the model has no points";
    return q;
  }
  if (gt_mesh.faces.empty()) {
    q.reason = "the ground-truth mesh has no faces";
    return q;
  }
  JR_CHECK(visible.empty() || visible.size() == samples.size(),
           "model quality: one visibility flag per sample needed");
  const MeshDistance dist(gt_mesh);
  const size_t stride = std::max<size_t>(
      1, (pts.size() + o.max_model_points - 1) / static_cast<size_t>(o.max_model_points));
  std::vector<double> d;
  d.reserve(pts.size() / stride + 1);
  for (size_t i = 0; i < pts.size(); i += stride) d.push_back(dist.Distance(pts[i]));
  const size_t mid = d.size() / 2;
  std::nth_element(d.begin(), d.begin() + static_cast<long>(mid), d.end());
  double med = d[mid];
  if (d.size() % 2 == 0) {  // median of an even count: mean of the two middle values (stats.h)
    const double lo = *std::max_element(d.begin(), d.begin() + static_cast<long>(mid));
    med = 0.5 * (lo + med);
  }
  q.accuracy_m = med;
  q.has_accuracy = true;

  // Completeness: hash the model points in cells of the radius, look in the 27 neighbours.
  const float cell = static_cast<float>(o.radius_m);
  auto key = [&](const Eigen::Vector3i& c) {
    return (static_cast<int64_t>(c.x()) * 73856093) ^ (static_cast<int64_t>(c.y()) * 19349663) ^
           (static_cast<int64_t>(c.z()) * 83492791);
  };
  auto cell_of = [&](const Eigen::Vector3f& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell)),
                           static_cast<int>(std::floor(p.y() / cell)),
                           static_cast<int>(std::floor(p.z() / cell)));
  };
  std::unordered_map<int64_t, std::vector<int>> grid;
  for (size_t i = 0; i < pts.size(); ++i) grid[key(cell_of(pts[i]))].push_back(static_cast<int>(i));
  const float r2 = cell * cell;
  long long considered = 0, covered = 0;
  for (size_t s = 0; s < samples.size(); ++s) {
    if (!visible.empty() && !visible[s]) continue;
    ++considered;
    const Eigen::Vector3f& p = samples[s].p_in_object;
    const Eigen::Vector3i c = cell_of(p);
    bool hit = false;
    for (int dz = -1; dz <= 1 && !hit; ++dz)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dx = -1; dx <= 1 && !hit; ++dx) {
          const auto g = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (g == grid.end()) continue;
          for (int i : g->second) {
            if ((pts[static_cast<size_t>(i)] - p).squaredNorm() <= r2) {
              hit = true;
              break;
            }
          }
        }
    covered += hit ? 1 : 0;
  }
  q.visible_samples = considered;
  if (considered == 0) {
    q.reason = "no part of the ground-truth surface was seen";
    return q;
  }
  q.completeness = static_cast<double>(covered) / static_cast<double>(considered);
  q.success = true;
  return q;
}

}  // namespace jr::eval
