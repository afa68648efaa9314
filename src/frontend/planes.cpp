#include "frontend/planes.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <queue>

#include "core/error.h"
#include "core/timer.h"

namespace jr {
namespace {

// Running first and second moments of a point set: a plane fit of the union of two sets is the
// fit of the summed moments, which is what makes AHC merging cheap.
struct Moments {
  double n = 0.0;
  double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  void Add(double x, double y, double z) {
    n += 1.0;
    sx += x;
    sy += y;
    sz += z;
    sxx += x * x;
    sxy += x * y;
    sxz += x * z;
    syy += y * y;
    syz += y * z;
    szz += z * z;
  }
  Moments& operator+=(const Moments& o) {
    n += o.n;
    sx += o.sx;
    sy += o.sy;
    sz += o.sz;
    sxx += o.sxx;
    sxy += o.sxy;
    sxz += o.sxz;
    syy += o.syy;
    syz += o.syz;
    szz += o.szz;
    return *this;
  }
  Eigen::Vector3d Mean() const { return Eigen::Vector3d(sx, sy, sz) / n; }
  // Sum over the points of (q . p)^2 and of q . p, for the products `pp` of a unit vector p
  // (see Products): the two parts of p^T C p = Quad / n - (Lin / n)^2 without forming C.
  double Quad(const double pp[6]) const {
    return sxx * pp[0] + syy * pp[1] + szz * pp[2] + sxy * pp[3] + sxz * pp[4] + syz * pp[5];
  }
  double Lin(const Eigen::Vector3d& p) const { return sx * p.x() + sy * p.y() + sz * p.z(); }
  Eigen::Matrix3d Covariance() const {
    const Eigen::Vector3d m = Mean();
    Eigen::Matrix3d c;
    c(0, 0) = sxx / n - m.x() * m.x();
    c(0, 1) = c(1, 0) = sxy / n - m.x() * m.y();
    c(0, 2) = c(2, 0) = sxz / n - m.x() * m.z();
    c(1, 1) = syy / n - m.y() * m.y();
    c(1, 2) = c(2, 1) = syz / n - m.y() * m.z();
    c(2, 2) = szz / n - m.z() * m.z();
    return c;
  }
};

// The products of a vector's coordinates that Moments::Quad weighs the second moments with.
void Products(const Eigen::Vector3d& p, double pp[6]) {
  pp[0] = p.x() * p.x();
  pp[1] = p.y() * p.y();
  pp[2] = p.z() * p.z();
  pp[3] = 2.0 * p.x() * p.y();
  pp[4] = 2.0 * p.x() * p.z();
  pp[5] = 2.0 * p.y() * p.z();
}

struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double mse = 0.0;  // smallest eigenvalue of the covariance = mean squared orthogonal distance
};

PlaneFit Fit(const Moments& m) {
  PlaneFit f;
  f.centroid = m.Mean();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(m.Covariance());
  f.mse = std::max(0.0, es.eigenvalues()(0));
  f.normal = es.eigenvectors().col(0).normalized();
  f.d = -f.normal.dot(f.centroid);
  if (f.d < 0.0) {  // orient towards the camera (the origin is on the positive side)
    f.normal = -f.normal;
    f.d = -f.d;
  }
  return f;
}

// The plane through `centroid` with `normal` (flipped towards the camera); mse is the mean squared
// distance of the points with covariance `cov` to it.
PlaneFit PlaneWithNormal(const Eigen::Vector3d& centroid, const Eigen::Vector3d& normal,
                         const Eigen::Matrix3d& cov) {
  PlaneFit f;
  f.centroid = centroid;
  f.normal = normal;
  f.mse = std::max(0.0, f.normal.dot(cov * f.normal));
  f.d = -f.normal.dot(f.centroid);
  if (f.d < 0.0) {
    f.normal = -f.normal;
    f.d = -f.d;
  }
  return f;
}

// Plane fit with the expected depth-noise scatter removed from the covariance. Depth noise moves
// points along their viewing rays, not along the plane normal, and grows with Z^2; on a plane seen
// at a grazing angle the plain total-least-squares normal tilts towards the rays (degrees on far
// side walls). Subtracting E[noise covariance] = mean(sigma_Z^2 r r^T) gives a consistent
// estimate. mse stays the plain mean squared distance to the returned plane.
PlaneFit FitDebiased(const Moments& m, const Eigen::Matrix3d& noise_scatter_upper) {
  const Eigen::Matrix3d cov = m.Covariance();
  Eigen::Matrix3d noise = noise_scatter_upper.selfadjointView<Eigen::Upper>();
  noise /= m.n;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov - noise);
  return PlaneWithNormal(m.Mean(), es.eigenvectors().col(0).normalized(), cov);
}

// The smallest eigenvalue of a symmetric 3x3 matrix (closed form, Smith 1961): the MSE of the
// plane fit without the eigenvectors, which the merge loop needs for every candidate pair.
double SmallestEigenvalue(const Eigen::Matrix3d& a) {
  const double p1 = a(0, 1) * a(0, 1) + a(0, 2) * a(0, 2) + a(1, 2) * a(1, 2);
  const double q = a.trace() / 3.0;
  if (p1 <= 1e-30 * (q * q + 1e-300)) return std::min({a(0, 0), a(1, 1), a(2, 2)});
  const double p2 = (a(0, 0) - q) * (a(0, 0) - q) + (a(1, 1) - q) * (a(1, 1) - q) +
                    (a(2, 2) - q) * (a(2, 2) - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  const Eigen::Matrix3d b = (a - q * Eigen::Matrix3d::Identity()) / p;
  const double r = std::clamp(b.determinant() / 2.0, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  return q + 2.0 * p * std::cos(phi + 2.0 * M_PI / 3.0);
}

// True when a complete block (no missing depth) bends or steps inside: the second differences of
// its row means and of its column means of inverse depth exceed k standard deviations of their
// noise. On a plane, 1/z is affine in (u, v), so those second differences are pure noise (the
// row mean of bs pixels has sigma_w / sqrt(bs), sigma_w = sigma_Z / z^2; a second difference
// sqrt(6) times that); a step between two parallel surfaces (a table edge over a leg 2.5 cm
// behind it) or a crease (a table top meeting its front edge) puts all its change into one line.
// A plane-fit MSE test misses both: the fit tilts to join the two strips.
bool Bent(const std::vector<float>& zbuf, int w, int u0, int v0, int bs, double z_mean, double k,
          int max_span) {
  double rows[64], cols[64];
  for (int t = 0; t < bs; ++t) rows[t] = cols[t] = 0.0;
  for (int dv = 0; dv < bs; ++dv) {
    const float* zr = &zbuf[static_cast<size_t>(v0 + dv) * w + u0];
    for (int du = 0; du < bs; ++du) {
      const double inv = 1.0 / zr[du];
      rows[dv] += inv;
      cols[du] += inv;
    }
  }
  const double sigma_w = DepthSigma(z_mean) / (z_mean * z_mean);
  const double limit = k * std::sqrt(6.0) * sigma_w * std::sqrt(static_cast<double>(bs));
  // rows[] and cols[] are sums of bs values: the limit is scaled by bs accordingly.
  // Spans s = 1..max_span lines: a crease's slope change adds up over s lines while the noise of
  // a second difference does not grow (a grazing face 2-3 px wide beside a leg's front face).
  for (int sp = 1; sp <= max_span; ++sp) {
    for (int t = sp; t + sp < bs; ++t) {
      if (std::fabs(rows[t + sp] - 2.0 * rows[t] + rows[t - sp]) > limit) return true;
      if (std::fabs(cols[t + sp] - 2.0 * cols[t] + cols[t - sp]) > limit) return true;
    }
  }
  return false;
}

// Mean squared distance of a point set (its moments) to a plane: n^T C n + (n.mean + d)^2.
double PartMse(const PlaneFit& f, const Moments& m) {
  const Eigen::Vector3d mean = m.Mean();
  const double off = f.normal.dot(mean) + f.d;
  return std::max(0.0, f.normal.dot(m.Covariance() * f.normal)) + off * off;
}

// The merge test on the parts: each part of a union must fit the union's plane within the MSE
// threshold at its own depth, not only the union on average (a small part far off the plane
// barely moves the union's MSE).
bool FitsPart(const PlaneFit& f, const Moments& m, const PlaneOptions& o) {
  return PartMse(f, m) <= o.MseThreshold(m.sz / m.n);
}

// A node's normal for the merge normal test: the eigenvector of its covariance with the expected
// depth-noise scatter sigma_Z(z)^2 r r^T removed (r = mean / z, the mean viewing ray; one depth
// for the whole node, which is exact enough for a test), and its uncertainty
// sigma_n = sigma_Z |r| / sqrt(N lambda_mid) in radians. Without the noise removal a small block
// seen at a grazing angle tilts towards its rays by sigma_Z^2 / lambda (17 deg for a 10 px block
// at 3 m), which would fail blocks of the plane they lie on.
struct NormalStat {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double sigma = 0.0;
};

// The block-level fit of a node for AHC with the noise debiasing of NodeNormal (one depth per
// node): the plane through the node's mean with the normal of C - sigma_Z^2 r r^T; mse is the mean
// squared distance to that plane. Beyond about 4 m the depth noise along the rays (sigma_Z |r|,
// 4-5 cm) exceeds a block pair's narrow extent, and the plain fit's smallest axis turns edge-on
// (the union of two blocks of a far wall got normals 70-90 deg off it); the part test then failed
// the wall's blocks against that plane and cut the wall into tilted pieces (5 deg at 5-6 m).
// With `ns`, also the node's NormalStat from the same eigen decomposition.
PlaneFit FitNode(const Moments& m, NormalStat* ns) {
  const Eigen::Vector3d mean = m.Mean();
  if (!(mean.z() > 0.0)) {
    if (ns) *ns = NormalStat();
    return Fit(m);
  }
  const Eigen::Vector3d ray = mean / mean.z();
  const double sz = DepthSigma(mean.z());
  const Eigen::Matrix3d cov = m.Covariance();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov - sz * sz * ray * ray.transpose());
  const Eigen::Vector3d normal = es.eigenvectors().col(0).normalized();
  if (ns) {
    ns->normal = normal;
    const double lambda_mid = std::max(es.eigenvalues()(1), 1e-12);
    ns->sigma = sz * ray.norm() / std::sqrt(m.n * lambda_mid);
  }
  return PlaneWithNormal(mean, normal, cov);
}

NormalStat NodeNormal(const Moments& m) {
  NormalStat s;
  FitNode(m, &s);
  return s;
}

// True when the node's normal is within the test's limit of the union's.
bool NormalAgrees(const NormalStat& part, const NormalStat& uni, const PlaneOptions& o) {
  const double c = std::min(1.0, std::fabs(part.normal.dot(uni.normal)));
  const double limit = o.merge_normal_k_sigma * part.sigma + o.merge_normal_eps_deg * M_PI / 180.0;
  return std::acos(c) <= limit;
}

struct Node {
  Moments m;
  PlaneFit fit;
  NormalStat ns;          // filled when the normal test is on
  std::vector<int> nbrs;  // slots of the neighbouring nodes
  // The order in which the nodes came to be (blocks by index, then one per merge): the ties of
  // the heap and of the candidate scan are broken by it, so the merge order does not depend on
  // which slot a merged node occupies.
  int key = 0;
  // The fit normal's products (Products), and Quad / Lin of the node's own moments with them:
  // the neighbour's half of a candidate score, fixed while the node lives.
  double pp[6] = {0, 0, 0, 0, 0, 0};
  double quad_own = 0.0, lin_own = 0.0;
  bool alive = true;
  void CacheProducts() {
    Products(fit.normal, pp);
    quad_own = m.Quad(pp);
    lin_own = m.Lin(fit.normal);
  }
};

struct HeapEntry {
  double mse;
  int key;   // Node::key: ties by creation order, deterministic
  int node;  // slot; stale when the node died or the slot holds a newer node (another key)
  bool operator>(const HeapEntry& o) const { return mse != o.mse ? mse > o.mse : key > o.key; }
};

int FindRoot(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// Replaces `from` by `to` in a neighbour list that holds `from` (`to` then appears once).
// Returns whether `to` was in the list already.
bool Relink(std::vector<int>& nbrs, int from, int to) {
  const auto f = std::find(nbrs.begin(), nbrs.end(), from);
  if (std::find(nbrs.begin(), nbrs.end(), to) != nbrs.end()) {
    nbrs.erase(f);
    return true;
  }
  *f = to;
  return false;
}

// Appends v * w + u to `queue` for every u of row v whose flag is set, in increasing u. The flags
// are read 8 at a time: most pixels are not seeds.
void QueueFlagged(const std::vector<unsigned char>& flags, int w, int v, std::vector<int>* queue) {
  const unsigned char* fl = flags.data();
  int u = 0;
  for (; u + 8 <= w; u += 8) {
    std::uint64_t word;
    std::memcpy(&word, fl + u, sizeof(word));
    if (word == 0) continue;
    for (int t = u; t < u + 8; ++t) {
      if (fl[t]) queue->push_back(v * w + t);
    }
  }
  for (; u < w; ++u) {
    if (fl[u]) queue->push_back(v * w + u);
  }
}

// Flags the pixels of a row (labels `lab`; `up` and `down` the rows above and below, the row itself
// at the image border) for which is_seed(k, left, right, up, down) holds: k the pixel's label, the
// others its 4 neighbours' indices into the rows (the pixel itself beyond the image border). The
// interior loop has no branch, so the compiler can vectorise it.
template <typename IsSeed>
void FlagRow(int w, const IsSeed& is_seed, std::vector<unsigned char>* flags) {
  unsigned char* fl = flags->data();
  if (w == 1) {
    fl[0] = is_seed(0, 0, 0);
    return;
  }
  fl[0] = is_seed(0, 0, 1);
  for (int u = 1; u + 1 < w; ++u) fl[u] = is_seed(u, u - 1, u + 1);
  fl[w - 1] = is_seed(w - 1, w - 2, w - 1);
}

// Per plane label: moments of its pixels' points (`all`, may be null) and, over the pixels inside
// the plane's block-level region (`region`: per block its plane, null = every pixel), the fit
// moments, the expected noise scatter sum of sigma_Z^2 r r^T (upper triangle; r = (rx, ry, 1), the
// direction along which a pixel's depth noise moves its point) when `scatter`, and the sum of
// sigma_Z^2 over all pixels when `sigma2`. One pass over the image.
struct Region {
  const std::vector<int>* block_plane = nullptr;
  int bs = 1, bw = 0, bh = 0;
};
// Without a region: every labelled pixel is a fit pixel (fit_block_region_only off).
void AccumulateLabelsPerPixel(const std::vector<int>& labels, const std::vector<float>& zbuf,
                              const std::vector<float>& ray_x, const std::vector<float>& ray_y,
                              int w, int h, std::vector<Moments>* all, std::vector<Moments>* fit,
                              std::vector<Eigen::Matrix3d>* scatter, std::vector<double>* sigma2) {
  Moments* all_m = all ? all->data() : nullptr;
  Moments* fit_m = fit ? fit->data() : nullptr;
  Eigen::Matrix3d* scatter_m = scatter ? scatter->data() : nullptr;
  double* sigma2_m = sigma2 ? sigma2->data() : nullptr;
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    const int* lab = &labels[row];
    const float* zr = &zbuf[row];
    for (int u = 0; u < w; ++u) {
      const int k = lab[u];
      if (k < 0) continue;
      const size_t sk = static_cast<size_t>(k);
      const double x = ray_x[u] * zr[u], y = ray_y[v] * zr[u], z = zr[u];
      if (all_m) all_m[sk].Add(x, y, z);
      const double sz = DepthSigma(zr[u]), s2 = sz * sz;
      if (sigma2_m) sigma2_m[sk] += s2;
      if (fit_m) fit_m[sk].Add(x, y, z);
      if (scatter_m) {
        const double rx = ray_x[u], ry = ray_y[v];
        Eigen::Matrix3d& ns = scatter_m[sk];
        ns(0, 0) += s2 * rx * rx;
        ns(0, 1) += s2 * rx * ry;
        ns(0, 2) += s2 * rx;
        ns(1, 1) += s2 * ry * ry;
        ns(1, 2) += s2 * ry;
        ns(2, 2) += s2;
      }
    }
  }
}

// AccumulateLabels with a block-level region: each block row's pixels of the block's own plane
// are summed in locals, with the point's coordinates factored by pixel row (x = rx z, y = ry z:
// per row only sums of z, z^2, rx z, rx z^2, rx^2 z^2 and of sigma_Z^2, sigma_Z^2 rx,
// sigma_Z^2 rx^2 are needed, ry is applied once per block row). The other labelled pixels (outside
// their plane's region) go to `all` and `sigma2` one by one. The same sums as the per-pixel loop
// up to rounding, with a plane's moments no longer loaded and stored per pixel (the refine phase,
// which runs it twice, went from 15.8 to 12.2 ms: docs/performance.md).
void AccumulateLabelsBlocked(const std::vector<int>& labels, const std::vector<float>& zbuf,
                             const std::vector<float>& ray_x, const std::vector<float>& ray_y,
                             int w, int h, const Region& region, std::vector<Moments>* all,
                             std::vector<Moments>* fit, std::vector<Eigen::Matrix3d>* scatter,
                             std::vector<double>* sigma2) {
  const double kSigmaC2 = DepthSigma(1.0) * DepthSigma(1.0);  // sigma_Z^2 = kSigmaC2 z^4
  Moments* all_m = all ? all->data() : nullptr;
  Moments* fit_m = fit ? fit->data() : nullptr;
  Eigen::Matrix3d* scatter_m = scatter ? scatter->data() : nullptr;
  double* sigma2_m = sigma2 ? sigma2->data() : nullptr;
  const int bs = region.bs, grid_w = region.bw * bs, grid_h = region.bh * bs;
  // One pixel outside every region: `all` and `sigma2` only.
  auto outside = [&](int k, int u, int v, float zf) {
    const double z = zf;
    if (all_m)
      all_m[k].Add(ray_x[static_cast<size_t>(u)] * zf, ray_y[static_cast<size_t>(v)] * zf, z);
    if (sigma2_m) sigma2_m[k] += kSigmaC2 * (z * z) * (z * z);
  };
  for (int v = 0; v < h; ++v) {
    const size_t row = static_cast<size_t>(v) * w;
    const int* lab = &labels[row];
    const float* zr = &zbuf[row];
    int u_free = 0;  // first column not covered by a region block of this row
    if (v < grid_h) {
      const int* row_blocks = &(*region.block_plane)[static_cast<size_t>(v / bs) * region.bw];
      const double ry = ray_y[static_cast<size_t>(v)];
      for (int bx = 0; bx < region.bw; ++bx) {
        const int kb = row_blocks[bx];
        const int u0 = bx * bs, u1 = u0 + bs;
        if (kb < 0) {
          for (int u = u0; u < u1; ++u) {
            if (lab[u] >= 0) outside(lab[u], u, v, zr[u]);
          }
          continue;
        }
        double n = 0, sz = 0, szz = 0, sxz = 0, sxzz = 0, sxxzz = 0, ss = 0, ssx = 0, ssxx = 0;
        int others = 0;
        for (int u = u0; u < u1; ++u) {
          const int k = lab[u];
          const bool in = k == kb;
          others += (k >= 0) & !in;
          const double z = in ? static_cast<double>(zr[u]) : 0.0;
          const double rx = ray_x[static_cast<size_t>(u)];
          const double zz = z * z, xz = rx * z, xzz = xz * z, s2 = kSigmaC2 * zz * zz;
          n += in ? 1.0 : 0.0;
          sz += z;
          szz += zz;
          sxz += xz;
          sxzz += xzz;
          sxxzz += xz * xz;
          ss += s2;
          ssx += s2 * rx;
          ssxx += s2 * rx * rx;
        }
        if (others > 0) {
          for (int u = u0; u < u1; ++u) {
            if (lab[u] >= 0 && lab[u] != kb) outside(lab[u], u, v, zr[u]);
          }
        }
        if (n == 0.0) continue;
        Moments m;
        m.n = n;
        m.sx = sxz;
        m.sy = ry * sz;
        m.sz = sz;
        m.sxx = sxxzz;
        m.sxy = ry * sxzz;
        m.sxz = sxzz;
        m.syy = ry * ry * szz;
        m.syz = ry * szz;
        m.szz = szz;
        const size_t sk = static_cast<size_t>(kb);
        if (fit_m) fit_m[sk] += m;
        if (all_m) all_m[sk] += m;
        if (sigma2_m) sigma2_m[sk] += ss;
        if (scatter_m) {
          Eigen::Matrix3d& ns = scatter_m[sk];
          ns(0, 0) += ssxx;
          ns(0, 1) += ry * ssx;
          ns(0, 2) += ssx;
          ns(1, 1) += ry * ry * ss;
          ns(1, 2) += ry * ss;
          ns(2, 2) += ss;
        }
      }
      u_free = grid_w;
    }
    for (int u = u_free; u < w; ++u) {
      if (lab[u] >= 0) outside(lab[u], u, v, zr[u]);
    }
  }
}

// Both: the blocked sums when there is a region, else every labelled pixel is a fit pixel.
void AccumulateLabels(const std::vector<int>& labels, const std::vector<float>& zbuf,
                      const std::vector<float>& ray_x, const std::vector<float>& ray_y, int w,
                      int h, const Region& region, std::vector<Moments>* all,
                      std::vector<Moments>* fit, std::vector<Eigen::Matrix3d>* scatter,
                      std::vector<double>* sigma2) {
  if (region.block_plane) {
    AccumulateLabelsBlocked(labels, zbuf, ray_x, ray_y, w, h, region, all, fit, scatter, sigma2);
  } else {
    AccumulateLabelsPerPixel(labels, zbuf, ray_x, ray_y, w, h, all, fit, scatter, sigma2);
  }
}

}  // namespace

void PlaneOptions::Check() const {
  JR_CHECK(block_size >= 3 && block_size <= 64, "planes.block_size must be in [3, 64], got ",
           block_size);
  JR_CHECK(max_missing_per_block >= 0 && max_missing_per_block < block_size * block_size,
           "planes.max_missing_per_block must be in [0, block_size^2), got ",
           max_missing_per_block);
  discontinuity.Check("planes.discontinuity");
  JR_CHECK(mse_k_sigma >= 0.0, "planes.mse_k_sigma must be >= 0, got ", mse_k_sigma);
  JR_CHECK(mse_eps_m >= 0.0, "planes.mse_eps_m must be >= 0, got ", mse_eps_m);
  JR_CHECK(block_step_k_sigma >= 0.0, "planes.block_step_k_sigma must be >= 0, got ",
           block_step_k_sigma);
  JR_CHECK(block_step_eps_m >= 0.0, "planes.block_step_eps_m must be >= 0, got ", block_step_eps_m);
  JR_CHECK(block_bend_k_sigma >= 0.0, "planes.block_bend_k_sigma must be >= 0, got ",
           block_bend_k_sigma);
  JR_CHECK(block_bend_max_span >= 1 && 2 * block_bend_max_span < block_size,
           "planes.block_bend_max_span must be in [1, (block_size - 1) / 2], got ",
           block_bend_max_span);
  JR_CHECK(block_mse_eps_m >= 0.0, "planes.block_mse_eps_m must be >= 0, got ", block_mse_eps_m);
  JR_CHECK(mse_k_sigma > 0.0 || mse_eps_m > 0.0,
           "planes: mse_k_sigma and mse_eps_m cannot both be 0");
  JR_CHECK(max_merge_angle_deg > 0.0 && max_merge_angle_deg <= 180.0,
           "planes.max_merge_angle_deg must be in (0, 180], got ", max_merge_angle_deg);
  JR_CHECK(merge_normal_k_sigma >= 0.0, "planes.merge_normal_k_sigma must be >= 0, got ",
           merge_normal_k_sigma);
  JR_CHECK(merge_normal_eps_deg >= 0.0, "planes.merge_normal_eps_deg must be >= 0, got ",
           merge_normal_eps_deg);
  JR_CHECK(min_plane_pixels >= 1, "planes.min_plane_pixels must be >= 1, got ", min_plane_pixels);
  JR_CHECK(max_rms_k_sigma >= 0.0, "planes.max_rms_k_sigma must be >= 0, got ", max_rms_k_sigma);
  JR_CHECK(rms_eps_m >= 0.0, "planes.rms_eps_m must be >= 0, got ", rms_eps_m);
  JR_CHECK(refine_reach_blocks >= -1, "planes.refine_reach_blocks must be >= -1, got ",
           refine_reach_blocks);
  JR_CHECK(support_k_sigma >= 0.0, "planes.support_k_sigma must be >= 0, got ", support_k_sigma);
  JR_CHECK(refine_k_sigma > 0.0, "planes.refine_k_sigma must be > 0, got ", refine_k_sigma);
  JR_CHECK(refine_max_color_step >= 0.0, "planes.refine_max_color_step must be >= 0, got ",
           refine_max_color_step);
  JR_CHECK(noise_along_normal_min > 0.0 && noise_along_normal_min <= 1.0,
           "planes.noise_along_normal_min must be in (0, 1], got ", noise_along_normal_min);
}

PlaneResult ExtractPlanes(const cv::Mat& depth, const Intrinsics& intrinsics,
                          const PlaneOptions& options, PlaneWorkspace* workspace,
                          const cv::Mat& bgr) {
  options.Check();
  PlaneResult result;
  if (depth.empty()) return result;
  JR_CHECK(depth.type() == CV_32FC1, "ExtractPlanes: depth must be CV_32FC1, got type ",
           depth.type());
  JR_CHECK(depth.cols == intrinsics.width && depth.rows == intrinsics.height,
           "ExtractPlanes: depth is ", depth.cols, "x", depth.rows, " but the intrinsics say ",
           intrinsics.width, "x", intrinsics.height);
  const int w = depth.cols, h = depth.rows;
  const bool color_gate = options.refine_max_color_step > 0.0 && !bgr.empty();
  if (color_gate) {
    JR_CHECK(bgr.type() == CV_8UC3 && bgr.isContinuous() && bgr.cols == w && bgr.rows == h,
             "ExtractPlanes: refine_max_color_step needs a continuous CV_8UC3 image of the depth's "
             "size, got type ",
             bgr.type(), " ", bgr.cols, "x", bgr.rows);
  }
  result.labels = cv::Mat(h, w, CV_32S, cv::Scalar(-1));

  // ---- Phase 1: organised point cloud, blocks, graph.
  Timer timer;
  // Depth with every invalid value as 0, and the rays: a pixel's point is (rx[u] z, ry[v] z, z).
  PlaneWorkspace local;
  PlaneWorkspace& ws = workspace ? *workspace : local;
  std::vector<float>& zbuf = ws.z;
  zbuf.resize(static_cast<size_t>(w) * h);
  std::vector<float> ray_x(static_cast<size_t>(w)), ray_y(static_cast<size_t>(h));
  for (int u = 0; u < w; ++u) ray_x[u] = static_cast<float>((u - intrinsics.cx) / intrinsics.fx);
  for (int v = 0; v < h; ++v) ray_y[v] = static_cast<float>((v - intrinsics.cy) / intrinsics.fy);
  for (int v = 0; v < h; ++v) {
    const float* zr = depth.ptr<float>(v);
    float* out = &zbuf[static_cast<size_t>(v) * w];
    for (int u = 0; u < w; ++u) out[u] = ValidDepth(zr[u]) ? zr[u] : 0.f;
  }
  auto z_at = [&](int u, int v) { return zbuf[static_cast<size_t>(v) * w + u]; };
  // A plane's coefficients in float, as the pixel distance tests use them, and the distance of
  // pixel (u, v) at depth z to it (the refinement's growth and the noise band).
  struct PlaneF {
    float nx, ny, nz, d;
  };
  auto distance = [&](const PlaneF& f, int u, int v, float z) {
    return std::fabs(f.nx * ray_x[static_cast<size_t>(u)] * z +
                     f.ny * ray_y[static_cast<size_t>(v)] * z + f.nz * z + f.d);
  };
  const DepthStepTest discontinuous(options.discontinuity);

  const int bs = options.block_size;
  const double bend_k = options.block_bend_k_sigma;
  const bool normal_test = options.merge_normal_k_sigma > 0.0;
  // A node's fit for AHC (debiased or plain) and, when the normal test is on, its NormalStat.
  auto fit_node = [&](const Moments& m, NormalStat* ns) {
    if (options.debias_merge) return FitNode(m, normal_test ? ns : nullptr);
    if (normal_test) *ns = NodeNormal(m);
    return Fit(m);
  };
  const int bw = w / bs, bh = h / bs;  // a partial last row/column of blocks is left to phase 3
  result.num_blocks = bw * bh;
  std::vector<Node> nodes(static_cast<size_t>(bw * bh));
  std::vector<char> block_valid(static_cast<size_t>(bw * bh), 0);
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      // Per column of the block (a lane), sums over its rows; the moments follow from them with
      // x = rx z and y = ry z. The lane loops have no branch and no cross-lane sums, so they
      // vectorise; the discontinuity tests run in float (DiscontinuityOptions::Threshold).
      double cnt[64], s_z[64], s_zz[64], s_yz[64], s_yzz[64], s_yyzz[64];
      for (int t = 0; t < bs; ++t) cnt[t] = s_z[t] = s_zz[t] = s_yz[t] = s_yzz[t] = s_yyzz[t] = 0.0;
      int missing = 0;
      bool broken = false;
      const int u0 = bx * bs;
      for (int v = by * bs; v < (by + 1) * bs; ++v) {
        const float* zr = &zbuf[static_cast<size_t>(v) * w + u0];
        const double ry = ray_y[static_cast<size_t>(v)];
        int row_missing = 0, disc = 0;
        for (int t = 0; t < bs; ++t) {
          const bool valid = zr[t] > 0.f;
          row_missing += valid ? 0 : 1;
          const double z = valid ? static_cast<double>(zr[t]) : 0.0;
          const double zz = z * z;
          cnt[t] += valid ? 1.0 : 0.0;
          s_z[t] += z;
          s_zz[t] += zz;
          s_yz[t] += ry * z;
          s_yzz[t] += ry * zz;
          s_yyzz[t] += ry * ry * zz;
        }
        for (int t = 0; t + 1 < bs; ++t) {
          disc |= (zr[t] > 0.f) & (zr[t + 1] > 0.f) & discontinuous(zr[t], zr[t + 1]);
        }
        if (v + 1 < (by + 1) * bs) {
          const float* zn = zr + w;
          for (int t = 0; t < bs; ++t) {
            disc |= (zr[t] > 0.f) & (zn[t] > 0.f) & discontinuous(zr[t], zn[t]);
          }
        }
        missing += row_missing;
        if (disc || missing > options.max_missing_per_block) {
          broken = true;
          break;
        }
      }
      Moments m;
      if (!broken) {
        for (int t = 0; t < bs; ++t) {
          const double rx = ray_x[static_cast<size_t>(u0 + t)];
          m.n += cnt[t];
          m.sx += rx * s_z[t];
          m.sy += s_yz[t];
          m.sz += s_z[t];
          m.sxx += rx * rx * s_zz[t];
          m.sxy += rx * s_yzz[t];
          m.sxz += rx * s_zz[t];
          m.syy += s_yyzz[t];
          m.syz += s_yzz[t];
          m.szz += s_zz[t];
        }
      }
      if (broken || m.n < 3) continue;
      if (bend_k > 0.0 && missing == 0 &&
          Bent(zbuf, w, bx * bs, by * bs, bs, m.sz / m.n, bend_k, options.block_bend_max_span)) {
        continue;
      }
      Node& node = nodes[static_cast<size_t>(by * bw + bx)];
      node.m = m;
      node.fit = fit_node(m, &node.ns);
      node.key = by * bw + bx;
      node.CacheProducts();
      if (node.fit.mse > options.BlockMseThreshold(node.fit.centroid.z())) continue;
      block_valid[static_cast<size_t>(by * bw + bx)] = 1;
    }
  }
  // Edges between 4-neighbouring blocks, cut at a step between them: the mean distance of each
  // block's border line (the pixels next to the other block) to the other block's plane. On one
  // surface, and across a crease, it is noise (sigma_Z / sqrt(block_size)); between two parallel
  // surfaces it is the step (a table edge over a leg 2.5 cm behind it: 10 sigma_Z at 1.3 m, but
  // below the pixel discontinuity threshold, which has to allow grazing surfaces).
  const double step_k = options.block_step_k_sigma;
  auto line_offset = [&](const PlaneFit& f, int u0, int v0, int du, int dv) {
    double sum = 0.0;
    int n = 0;
    for (int t = 0; t < bs; ++t) {
      const int u = u0 + t * du, v = v0 + t * dv;
      const float z = z_at(u, v);
      if (z <= 0.f) continue;
      sum += f.normal.dot(Eigen::Vector3d(ray_x[static_cast<size_t>(u)] * z,
                                          ray_y[static_cast<size_t>(v)] * z, z)) +
             f.d;
      ++n;
    }
    return n > 0 ? std::fabs(sum / n) : 0.0;
  };
  // a: block (bx, by); b: its right (right = true) or lower neighbour.
  auto stepped = [&](int bx, int by, bool right) {
    if (step_k <= 0.0) return false;
    const Node& na = nodes[static_cast<size_t>(by * bw + bx)];
    const Node& nb = nodes[static_cast<size_t>(by * bw + bx + (right ? 1 : bw))];
    double ab, ba;
    if (right) {  // a's last column against b's plane, b's first column against a's plane
      ab = line_offset(nb.fit, (bx + 1) * bs - 1, by * bs, 0, 1);
      ba = line_offset(na.fit, (bx + 1) * bs, by * bs, 0, 1);
    } else {
      ab = line_offset(nb.fit, bx * bs, (by + 1) * bs - 1, 1, 0);
      ba = line_offset(na.fit, bx * bs, (by + 1) * bs, 1, 0);
    }
    const double z = 0.5 * (na.fit.centroid.z() + nb.fit.centroid.z());
    return 0.5 * (ab + ba) > step_k * DepthSigma(z) + options.block_step_eps_m;
  };
  std::vector<char> right_ok(static_cast<size_t>(bw * bh), 0), down_ok(right_ok.size(), 0);
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      const size_t i = static_cast<size_t>(by * bw + bx);
      if (!block_valid[i]) continue;
      if (bx + 1 < bw && block_valid[i + 1]) right_ok[i] = !stepped(bx, by, true);
      if (by + 1 < bh && block_valid[i + static_cast<size_t>(bw)]) {
        down_ok[i] = !stepped(bx, by, false);
      }
    }
  }
  std::priority_queue<HeapEntry, std::vector<HeapEntry>, std::greater<HeapEntry>> heap;
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      const int i = by * bw + bx;
      Node& node = nodes[static_cast<size_t>(i)];
      if (!block_valid[static_cast<size_t>(i)]) {
        node.alive = false;
        continue;
      }
      ++result.num_valid_blocks;
      if (bx > 0 && right_ok[static_cast<size_t>(i - 1)]) node.nbrs.push_back(i - 1);
      if (bx + 1 < bw && right_ok[static_cast<size_t>(i)]) node.nbrs.push_back(i + 1);
      if (by > 0 && down_ok[static_cast<size_t>(i - bw)]) node.nbrs.push_back(i - bw);
      if (by + 1 < bh && down_ok[static_cast<size_t>(i)]) node.nbrs.push_back(i + bw);
      heap.push({node.fit.mse, node.key, i});
    }
  }
  result.init_ms = timer.ElapsedMs();

  // ---- Phase 2: AHC merging.
  timer.Reset();
  const double cos_merge = std::cos(options.max_merge_angle_deg * M_PI / 180.0);
  std::vector<int> parent(nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> final_nodes;  // slots of the nodes that became planes (block-level)
  // A merged node takes the slot of the popped node a (its partner's slot dies): the neighbours
  // of a keep their links, only the partner's few neighbours are relinked.
  int next_key = static_cast<int>(nodes.size());
  while (!heap.empty()) {
    const HeapEntry top = heap.top();
    heap.pop();
    const int a = top.node;
    if (!nodes[static_cast<size_t>(a)].alive || nodes[static_cast<size_t>(a)].key != top.key) {
      continue;
    }
    // Candidate ranking by n^T C n with either node's normal: an upper bound on the merged
    // MSE (the smallest eigenvalue of C) that is tight for neighbours on the same plane and
    // ~30x cheaper than the eigenvalue; the winner is then tested with its exact MSE.
    // n^T C n of the union comes from the two nodes' moment sums (Moments::Quad / Lin) without
    // forming the union's covariance: this scan visits every neighbour of the popped node, and a
    // large plane's node is popped after each block it absorbs (210k visits on the room frame).
    int best = -1;
    double best_score = 1e300;
    const Node& node_a = nodes[static_cast<size_t>(a)];
    const Eigen::Vector3d na_normal = node_a.fit.normal;
    const double* pa = node_a.pp;
    const double quad_aa = node_a.quad_own, lin_aa = node_a.lin_own;
    int best_key = 0;
    for (const int b : node_a.nbrs) {
      const Node& nb = nodes[static_cast<size_t>(b)];
      const Eigen::Vector3d& nb_normal = nb.fit.normal;
      if (std::fabs(nb_normal.dot(na_normal)) < cos_merge) continue;
      const double inv_n = 1.0 / (node_a.m.n + nb.m.n);
      const double la = (lin_aa + nb.m.Lin(na_normal)) * inv_n;
      const double score_a = (quad_aa + nb.m.Quad(pa)) * inv_n - la * la;
      const double lb = (node_a.m.Lin(nb_normal) + nb.lin_own) * inv_n;
      const double score_b = (node_a.m.Quad(nb.pp) + nb.quad_own) * inv_n - lb * lb;
      const double score = std::min(score_a, score_b);
      if (score < best_score || (score == best_score && nb.key < best_key)) {
        best = b;
        best_key = nb.key;
        best_score = score;
      }
    }
    Moments best_m = node_a.m;
    if (best >= 0) best_m += nodes[static_cast<size_t>(best)].m;
    if (best >= 0 &&
        SmallestEigenvalue(best_m.Covariance()) > options.MseThreshold(best_m.sz / best_m.n)) {
      best = -1;
    }
    PlaneFit best_fit;
    NormalStat best_ns;
    if (best >= 0) best_fit = fit_node(best_m, &best_ns);
    if (best >= 0 &&
        ((options.merge_part_test &&
          (!FitsPart(best_fit, nodes[static_cast<size_t>(a)].m, options) ||
           !FitsPart(best_fit, nodes[static_cast<size_t>(best)].m, options))) ||
         (normal_test && (!NormalAgrees(nodes[static_cast<size_t>(a)].ns, best_ns, options) ||
                          !NormalAgrees(nodes[static_cast<size_t>(best)].ns, best_ns, options))))) {
      // The union's average fit passes but one part lies off the merged plane (a step between
      // two parallel surfaces, e.g. a table's front edge and a leg 2.5 cm behind it), or one
      // part's normal is off the union's beyond its noise (a curved surface touching a plane):
      // these two never merge; a stays in the heap to merge with its other neighbours.
      auto& na = nodes[static_cast<size_t>(a)].nbrs;
      auto& nb = nodes[static_cast<size_t>(best)].nbrs;
      na.erase(std::remove(na.begin(), na.end(), best), na.end());
      nb.erase(std::remove(nb.begin(), nb.end(), a), nb.end());
      heap.push({nodes[static_cast<size_t>(a)].fit.mse, nodes[static_cast<size_t>(a)].key, a});
      continue;
    }
    if (best < 0) {
      // Final: it can merge with nothing; keep it if it is large enough, detach it either way.
      Node& na = nodes[static_cast<size_t>(a)];
      na.alive = false;
      if (na.m.n >= options.min_plane_pixels) final_nodes.push_back(a);
      for (const int b : na.nbrs) {
        auto& nn = nodes[static_cast<size_t>(b)].nbrs;
        nn.erase(std::remove(nn.begin(), nn.end(), a), nn.end());
      }
      na.nbrs.clear();
      continue;
    }
    // a becomes the union: its neighbours minus best, plus best's other neighbours, each once.
    Node& na = nodes[static_cast<size_t>(a)];
    Node& nb = nodes[static_cast<size_t>(best)];
    na.m = best_m;
    na.fit = best_fit;
    na.ns = best_ns;
    na.key = next_key++;
    na.CacheProducts();
    na.nbrs.erase(std::find(na.nbrs.begin(), na.nbrs.end(), best));
    for (const int x : nb.nbrs) {
      if (x == a) continue;
      if (!Relink(nodes[static_cast<size_t>(x)].nbrs, best, a)) na.nbrs.push_back(x);
    }
    nb.alive = false;
    nb.nbrs.clear();
    parent[static_cast<size_t>(best)] = a;
    heap.push({na.fit.mse, na.key, a});
  }
  // Block -> plane (block-level).
  std::vector<int> root_plane(nodes.size(), -1);
  for (size_t k = 0; k < final_nodes.size(); ++k) {
    root_plane[static_cast<size_t>(final_nodes[k])] = static_cast<int>(k);
  }
  std::vector<int> block_plane(static_cast<size_t>(bw * bh), -1);
  for (int i = 0; i < bw * bh; ++i) {
    if (block_valid[static_cast<size_t>(i)]) {
      block_plane[static_cast<size_t>(i)] = root_plane[static_cast<size_t>(FindRoot(parent, i))];
    }
  }
  result.merge_ms = timer.ElapsedMs();

  // ---- Phase 3: pixel-level refinement.
  timer.Reset();
  // Depth noise dz moves a pixel's point by dz r (r = (rx, ry, 1)), so its distance to a plane
  // with normal n by dz n.r: the distance noise is sigma_Z |n.r| (= sigma_Z |d| / Z on the plane).
  // A floor seen from 1.2 m at 4 m has |n.r| = 0.3: a band of 3 sigma_Z (7 cm) took the lower 8 cm
  // of a box standing on it. With {refine,support}_noise_along_normal the refinement's growth or
  // the band uses clamp(|n.r|, noise_along_normal_min, 1) sigma_Z; off: sigma_Z.
  const float min_factor = static_cast<float>(options.noise_along_normal_min);
  auto noise_factor = [&](float nx, float ny, float nz, int u, int v, bool on) {
    if (!on) return 1.f;
    return std::clamp(
        std::fabs(nx * ray_x[static_cast<size_t>(u)] + ny * ray_y[static_cast<size_t>(v)] + nz),
        min_factor, 1.f);
  };
  const int num_planes = static_cast<int>(final_nodes.size());
  std::vector<PlaneFit> fits(static_cast<size_t>(num_planes));
  for (int k = 0; k < num_planes; ++k) {
    fits[static_cast<size_t>(k)] =
        nodes[static_cast<size_t>(final_nodes[static_cast<size_t>(k)])].fit;
  }
  std::vector<int>& labels = ws.labels;
  labels.assign(static_cast<size_t>(w) * h, -1);
  // The pixels each plane is fitted to: its labelled pixels inside its block-level region (the
  // blocks that passed every block test and merged into it), so that the pixels grown beyond
  // (which only have to be within refine_k_sigma of the plane) cannot tilt it: a toy's belly
  // touching a 5 cm table edge tilted the edge by 13 deg. All labelled pixels when
  // fit_block_region_only is off.
  Region region;
  if (options.fit_block_region_only && bw > 0 && bh > 0) {
    region.block_plane = &block_plane;
    region.bs = bs;
    region.bw = bw;
    region.bh = bh;
  }
  auto fill_block = [&](int bx, int by, int k) {
    for (int v = by * bs; v < (by + 1) * bs; ++v) {
      for (int u = bx * bs; u < (bx + 1) * bs; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        if (zbuf[i] <= 0.f) continue;
        labels[i] = k;
      }
    }
  };
  if (!options.refine) {
    for (int by = 0; by < bh; ++by) {
      for (int bx = 0; bx < bw; ++bx) {
        const int k = block_plane[static_cast<size_t>(by * bw + bx)];
        if (k >= 0) fill_block(bx, by, k);
      }
    }
  } else {
    // Erode: a block keeps its pixels only if its 4 neighbours are in the same plane (the image
    // border does not erode). A plane without any interior block keeps all its blocks.
    std::vector<char> has_core(static_cast<size_t>(num_planes), 0);
    auto same = [&](int bx, int by, int k) {
      if (bx < 0 || by < 0 || bx >= bw || by >= bh) return true;
      return block_plane[static_cast<size_t>(by * bw + bx)] == k;
    };
    std::vector<char> block_core(static_cast<size_t>(bw * bh), 0);
    for (int by = 0; by < bh; ++by) {
      for (int bx = 0; bx < bw; ++bx) {
        const int k = block_plane[static_cast<size_t>(by * bw + bx)];
        if (k < 0) continue;
        if (same(bx - 1, by, k) && same(bx + 1, by, k) && same(bx, by - 1, k) &&
            same(bx, by + 1, k)) {
          block_core[static_cast<size_t>(by * bw + bx)] = 1;
          has_core[static_cast<size_t>(k)] = 1;
        }
      }
    }
    for (int by = 0; by < bh; ++by) {
      for (int bx = 0; bx < bw; ++bx) {
        const int k = block_plane[static_cast<size_t>(by * bw + bx)];
        if (k < 0) continue;
        if (block_core[static_cast<size_t>(by * bw + bx)] || !has_core[static_cast<size_t>(k)]) {
          fill_block(bx, by, k);
        }
      }
    }
    // Grow from the cores: a pixel may be taken over by a plane it is closer to. Two passes:
    // the first with the merge-level fits, the second with the fits of the first pass's pixels.
    // Core pixels are not exempt: a block straddling a crease can pass the merge threshold (its
    // eps) with a few rows of the adjacent face, and on a narrow plane (a table edge, a leg)
    // those rows tilt the normal by degrees; they go to the adjacent plane when it is closer, and
    // pixels further than refine_k_sigma sigma_Z from their plane are released.
    // Where each plane may grow: the blocks within refine_reach_blocks of its block-level region
    // (Feng et al. refine only the boundary region). Unbounded growth lets a plane follow a
    // surface that touches it tangentially (a toy's belly hanging in front of a table edge stays
    // within 3 sigma_Z of the edge's plane along a wide band).
    const int reach = options.refine_reach_blocks;
    std::vector<int> near_start, near_planes;
    if (reach >= 0) {
      near_start.assign(static_cast<size_t>(bw * bh) + 1, 0);
      for (int by = 0; by < bh; ++by) {
        for (int bx = 0; bx < bw; ++bx) {
          const size_t b = static_cast<size_t>(by * bw + bx);
          near_start[b] = static_cast<int>(near_planes.size());
          for (int y = std::max(0, by - reach); y <= std::min(bh - 1, by + reach); ++y) {
            for (int x = std::max(0, bx - reach); x <= std::min(bw - 1, bx + reach); ++x) {
              const int k = block_plane[static_cast<size_t>(y * bw + x)];
              if (k < 0) continue;
              if (std::find(near_planes.begin() + near_start[b], near_planes.end(), k) ==
                  near_planes.end()) {
                near_planes.push_back(k);
              }
            }
          }
        }
      }
      near_start[static_cast<size_t>(bw * bh)] = static_cast<int>(near_planes.size());
    }
    // Block column and row of each pixel column and row (clamped to the grid, as the last partial
    // blocks belong to the last full ones): no integer division per grown pixel.
    std::vector<int> block_of_u(static_cast<size_t>(w)), block_of_v(static_cast<size_t>(h));
    for (int u = 0; u < w; ++u) block_of_u[static_cast<size_t>(u)] = std::min(u / bs, bw - 1);
    for (int v = 0; v < h; ++v) block_of_v[static_cast<size_t>(v)] = std::min(v / bs, bh - 1);
    auto may_grow = [&](int k, int u, int v) {  // may plane k grow into pixel (u, v)?
      if (reach < 0) return true;
      const size_t b = static_cast<size_t>(block_of_v[static_cast<size_t>(v)] * bw +
                                           block_of_u[static_cast<size_t>(u)]);
      for (int t = near_start[b]; t < near_start[b + 1]; ++t) {
        if (near_planes[static_cast<size_t>(t)] == k) return true;
      }
      return false;
    };
    std::vector<float>& best = ws.best;
    best.assign(static_cast<size_t>(w) * h, 1e30f);
    std::vector<int>& queue = ws.queue;
    const float k_sigma0 = static_cast<float>(options.refine_k_sigma);
    const double color_step = options.refine_max_color_step;
    // The planes' coefficients in float (converted once per pass rather than per pixel; the
    // same values).
    std::vector<PlaneF> planes_f(static_cast<size_t>(num_planes));
    // The pixel's distance-to-plane threshold in units of k sigma_Z (see noise_factor).
    const bool refine_noise = options.refine_noise_along_normal;
    // Queues a row's plane pixels that touch another label (or none): the growth's seeds.
    std::vector<unsigned char> flags(static_cast<size_t>(w));
    auto queue_border_row = [&](int v) {
      const int* lab = &labels[static_cast<size_t>(v) * w];
      // The rows above and below; the row itself at the image border (no neighbour there).
      const int* up = v > 0 ? lab - w : lab;
      const int* down = v + 1 < h ? lab + w : lab;
      FlagRow(
          w,
          [&](int u, int l, int r) {
            const int k = lab[u];
            return static_cast<unsigned char>(
                (k >= 0) & ((lab[l] != k) | (lab[r] != k) | (up[u] != k) | (down[u] != k)));
          },
          &flags);
      QueueFlagged(flags, w, v, &queue);
    };
    for (int pass = 0; pass < 2; ++pass) {
      const float k_sigma = k_sigma0;
      if (pass == 1) {
        std::vector<Moments> m1(static_cast<size_t>(num_planes));
        std::vector<Eigen::Matrix3d> ns1(static_cast<size_t>(num_planes), Eigen::Matrix3d::Zero());
        AccumulateLabels(labels, zbuf, ray_x, ray_y, w, h, region, nullptr, &m1,
                         options.debias_noise ? &ns1 : nullptr, nullptr);
        for (int k = 0; k < num_planes; ++k) {
          const size_t sk = static_cast<size_t>(k);
          if (m1[sk].n < 3) continue;
          fits[sk] = options.debias_noise ? FitDebiased(m1[sk], ns1[sk]) : Fit(m1[sk]);
        }
      }
      for (int k = 0; k < num_planes; ++k) {
        const PlaneFit& f = fits[static_cast<size_t>(k)];
        planes_f[static_cast<size_t>(k)] = {
            static_cast<float>(f.normal.x()), static_cast<float>(f.normal.y()),
            static_cast<float>(f.normal.z()), static_cast<float>(f.d)};
      }
      // Release the pixels beyond k sigma_Z of their plane, row by row; a row's border pixels
      // are queued once the next row is released too (the same seeds, in the same order, as a
      // second pass over the image).
      queue.clear();
      for (int v = 0; v < h; ++v) {
        const size_t row = static_cast<size_t>(v) * w;
        int* lab = &labels[row];
        const float* zr = &zbuf[row];
        float* br = &best[row];
        // Per run of one label, so that the run's loop has no branch and vectorises.
        for (int u = 0; u < w;) {
          const int k = lab[u];
          int end = u + 1;
          while (end < w && lab[end] == k) ++end;
          if (k >= 0) {
            const PlaneF f = planes_f[static_cast<size_t>(k)];
            for (int t = u; t < end; ++t) {
              const float z = zr[t];
              const float dist = distance(f, t, v, z);
              const bool out = dist > k_sigma * static_cast<float>(DepthSigma(z));
              lab[t] = out ? -1 : k;
              br[t] = out ? 1e30f : dist;
            }
          }
          u = end;
        }
        if (v > 0) queue_border_row(v - 1);
      }
      if (h > 0) queue_border_row(h - 1);
      for (size_t head = 0; head < queue.size(); ++head) {
        const int i = queue[head];
        const int k = labels[static_cast<size_t>(i)];
        if (k < 0) continue;
        const PlaneF& f = planes_f[static_cast<size_t>(k)];
        const float zi = zbuf[static_cast<size_t>(i)];
        const int v = i / w, u = i - v * w;
        const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1,
                           v + 1 < h ? i + w : -1};
        const int nu[4] = {u - 1, u + 1, u, u}, nv[4] = {v, v, v - 1, v + 1};
        for (int t = 0; t < 4; ++t) {
          const int j = nb[t];
          if (j < 0) continue;
          const size_t sj = static_cast<size_t>(j);
          if (labels[sj] == k) continue;
          const float zj = zbuf[sj];
          if (zj <= 0.f || discontinuous(zi, zj) || !may_grow(k, nu[t], nv[t])) continue;
          const float dist = distance(f, nu[t], nv[t], zj);
          // Into a free pixel within the distance noise; from another plane within sigma_Z
          // when closer (a narrow grazing face takes back its rows from a front face's block).
          const float limit = k_sigma * static_cast<float>(DepthSigma(zj));
          if (refine_noise) {
            const float scale =
                labels[sj] < 0 ? noise_factor(f.nx, f.ny, f.nz, nu[t], nv[t], true) : 1.f;
            if (dist > limit * scale || dist >= best[sj]) continue;
          } else if (dist > limit || dist >= best[sj]) {
            continue;
          }
          // Last: the colour test only for a pixel that passes the distance tests.
          if (color_gate && labels[sj] < 0) {
            const unsigned char* ci = bgr.data + 3 * static_cast<size_t>(i);
            const unsigned char* cj = bgr.data + 3 * sj;
            const int step = std::max(
                {std::abs(ci[0] - cj[0]), std::abs(ci[1] - cj[1]), std::abs(ci[2] - cj[2])});
            if (step > color_step) continue;
          }
          best[sj] = dist;
          labels[sj] = k;
          queue.push_back(j);
        }
      }
    }
  }

  // Re-fit each plane to its final pixels; drop the small ones; order by size.
  std::vector<Moments> moments(static_cast<size_t>(num_planes));
  std::vector<double> sigma2_sum(static_cast<size_t>(num_planes), 0.0);
  // Expected noise scatter per plane: sum of sigma_Z^2 r r^T with r = (rx, ry, 1), the direction
  // along which each pixel's depth noise moves its point.
  std::vector<Eigen::Matrix3d> noise_scatter(static_cast<size_t>(num_planes),
                                             Eigen::Matrix3d::Zero());
  std::vector<Moments> fit_moments(static_cast<size_t>(num_planes));
  AccumulateLabels(labels, zbuf, ray_x, ray_y, w, h, region, &moments, &fit_moments,
                   options.debias_noise ? &noise_scatter : nullptr, &sigma2_sum);
  std::vector<int> order;
  std::vector<PlaneFit> final_fits(static_cast<size_t>(num_planes));
  for (int k = 0; k < num_planes; ++k) {
    const Moments& m = moments[static_cast<size_t>(k)];
    if (m.n < options.min_plane_pixels) continue;
    const Moments& fm =
        fit_moments[static_cast<size_t>(k)].n >= 3 ? fit_moments[static_cast<size_t>(k)] : m;
    PlaneFit& f = final_fits[static_cast<size_t>(k)];
    f = options.debias_noise ? FitDebiased(fm, noise_scatter[static_cast<size_t>(k)]) : Fit(fm);
    // Centroid (projected onto the plane) and MSE over all the plane's pixels, against the plane
    // fitted to its region.
    const Eigen::Vector3d mean = m.Mean();
    f.centroid = mean - (f.normal.dot(mean) + f.d) * f.normal;
    f.mse = PartMse(f, m);
    if (options.max_rms_k_sigma > 0.0) {
      const double limit = options.max_rms_k_sigma * options.max_rms_k_sigma *
                               sigma2_sum[static_cast<size_t>(k)] / m.n +
                           options.rms_eps_m * options.rms_eps_m;
      if (final_fits[static_cast<size_t>(k)].mse > limit) continue;
    }
    order.push_back(k);
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return moments[static_cast<size_t>(a)].n > moments[static_cast<size_t>(b)].n;
  });
  std::vector<int> remap(static_cast<size_t>(num_planes), -1);
  for (size_t r = 0; r < order.size(); ++r) {
    const int k = order[r];
    remap[static_cast<size_t>(k)] = static_cast<int>(r);
    const PlaneFit& f = final_fits[static_cast<size_t>(k)];
    PlaneMeasurement p;
    p.normal = f.normal;
    p.d = f.d;
    p.centroid = f.centroid;
    p.pixel_count = static_cast<int>(moments[static_cast<size_t>(k)].n);
    p.mse = f.mse;
    result.planes.push_back(p);
  }
  // The output ids; with the noise band below, `labels` becomes them too, in place (no new image
  // buffer: a fresh 1.2 MB allocation per frame cost more in page faults than the band itself).
  const bool band = options.support_k_sigma > 0.0 && !result.planes.empty();
  for (int v = 0; v < h; ++v) {
    int* out = result.labels.ptr<int>(v);
    int* lab = &labels[static_cast<size_t>(v) * w];
    for (int u = 0; u < w; ++u) {
      const int k = lab[u];
      out[u] = k >= 0 ? remap[static_cast<size_t>(k)] : -1;
      if (band) lab[u] = out[u];
    }
  }
  // The planes' noise bands: unlabelled pixels connected to a plane (no depth discontinuity)
  // through pixels within support_k_sigma sigma_Z of its final fit. They stay off the plane (its
  // reach is bounded) but are not object material either: the depth segments skip them, so an
  // object standing on a table is not joined to the table pixels around its contact line.
  if (band) {  // `labels` holds the output ids (above) and also marks the band
    std::vector<int>& queue = ws.queue;
    queue.clear();
    auto is_free = [](int label, float z) { return (label < 0) & (z > 0.f); };
    std::vector<unsigned char> flags(static_cast<size_t>(w));
    for (int v = 0; v < h; ++v) {  // seeds: plane pixels next to an unlabelled valid pixel
      const size_t row = static_cast<size_t>(v) * w;
      const int* lab = &labels[row];
      const float* zr = &zbuf[row];
      // The rows above and below; the row itself at the image border (a plane pixel: not free).
      const size_t up = v > 0 ? row - w : row, down = v + 1 < h ? row + w : row;
      const int* lab_up = &labels[up];
      const int* lab_down = &labels[down];
      const float* z_up = &zbuf[up];
      const float* z_down = &zbuf[down];
      FlagRow(
          w,
          [&](int u, int l, int r) {
            return static_cast<unsigned char>(
                (lab[u] >= 0) & (is_free(lab[l], zr[l]) | is_free(lab[r], zr[r]) |
                                 is_free(lab_up[u], z_up[u]) | is_free(lab_down[u], z_down[u])));
          },
          &flags);
      QueueFlagged(flags, w, v, &queue);
    }
    const float ks = static_cast<float>(options.support_k_sigma);
    for (size_t head = 0; head < queue.size(); ++head) {
      const int i = queue[head];
      const PlaneMeasurement& pm =
          result.planes[static_cast<size_t>(labels[static_cast<size_t>(i)])];
      const PlaneF f{static_cast<float>(pm.normal.x()), static_cast<float>(pm.normal.y()),
                     static_cast<float>(pm.normal.z()), static_cast<float>(pm.d)};
      const float zi = zbuf[static_cast<size_t>(i)];
      const int v = i / w, u = i - v * w;
      const int nb[4] = {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1,
                         v + 1 < h ? i + w : -1};
      const int nu[4] = {u - 1, u + 1, u, u}, nv[4] = {v, v, v - 1, v + 1};
      for (int t = 0; t < 4; ++t) {
        const int j = nb[t];
        if (j < 0 || labels[static_cast<size_t>(j)] >= 0) continue;
        const float zj = zbuf[static_cast<size_t>(j)];
        if (zj <= 0.f || discontinuous(zi, zj)) continue;
        const int uj = nu[t], vj = nv[t];
        if (distance(f, uj, vj, zj) >
            ks * static_cast<float>(DepthSigma(zj)) *
                noise_factor(f.nx, f.ny, f.nz, uj, vj, options.support_noise_along_normal)) {
          continue;
        }
        labels[static_cast<size_t>(j)] = labels[static_cast<size_t>(i)];
        result.support_pixels.push_back(j);
        queue.push_back(j);
      }
    }
    std::sort(result.support_pixels.begin(), result.support_pixels.end());
  }
  result.refine_ms = timer.ElapsedMs();
  return result;
}

}  // namespace jr
