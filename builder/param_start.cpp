// §4.2 start maps: free-boundary LSCM (Lévy et al. 2002) when it is injective, else Tutte's embedding with
// mean-value weights (Floater 2003) on a convex boundary, bijective by Floater's theorem.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "param_detail.h"

namespace mcgim::detail {
namespace {

// An injective LSCM start with L2 stretch below this is taken without trying Tutte.
constexpr double kGoodStart = 1.05;

// Free-boundary LSCM: Σ A ((J00 − J11)² + (J01 + J10)²) with two far-apart boundary vertices pinned.
bool lscmStart(const LocalChart& c, const std::vector<Frame>& frames, std::vector<double>& x) {
  const auto& loop = c.loops[c.outer_loop];
  if (loop.size() < 3) return false;
  auto farthest = [&](uint32_t from) {
    uint32_t best = loop[0];
    double bd = -1;
    for (uint32_t v : loop) {
      double d = length2(c.positions[v] - c.positions[from]);
      if (d > bd) bd = d, best = v;
    }
    return best;
  };
  uint32_t p0 = farthest(loop[0]), p1 = farthest(p0);
  if (p0 == p1) return false;
  const size_t n = 2 * c.vertices.size();
  x.assign(n, 0);
  x[2 * p1] = length(c.positions[p1] - c.positions[p0]);
  std::vector<int> free_index(n, -1);
  int nfree = 0;
  for (size_t i = 0; i < n; ++i)
    if (i / 2 != p0 && i / 2 != p1) free_index[i] = nfree++;
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nfree);
  for (size_t t = 0; t < c.faces.size(); ++t) {
    const Frame& fr = frames[t];
    if (fr.area <= 0) continue;
    const Face& f = c.faces[t];
    double r1[6], r2[6];
    int dof[6];
    for (int m = 0; m < 3; ++m) {
      dof[2 * m] = 2 * f[m];
      dof[2 * m + 1] = 2 * f[m] + 1;
      r1[2 * m] = fr.g[m][0];
      r1[2 * m + 1] = -fr.g[m][1];
      r2[2 * m] = fr.g[m][1];
      r2[2 * m + 1] = fr.g[m][0];
    }
    for (int p = 0; p < 6; ++p) {
      int fp = free_index[dof[p]];
      if (fp < 0) continue;
      for (int q = 0; q < 6; ++q) {
        double v = fr.area * (r1[p] * r1[q] + r2[p] * r2[q]);
        int fq = free_index[dof[q]];
        if (fq >= 0)
          trip.emplace_back(fp, fq, v);
        else
          rhs[fp] -= v * x[dof[q]];
      }
    }
  }
  Eigen::SparseMatrix<double> a(nfree, nfree);
  a.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  if (solver.info() != Eigen::Success) return false;
  Eigen::VectorXd sol = solver.solve(rhs);
  if (!sol.allFinite()) return false;
  for (size_t i = 0; i < n; ++i)
    if (free_index[i] >= 0) x[i] = sol[free_index[i]];
  return true;
}

// The boundary shape of a Tutte start: an ellipse with semi-axes ra (along `angle`) and rb.
struct Ellipse {
  double ra = 1, rb = 1, angle = 0;
};

// Principal axes of a set of uv points (the LSCM map): elongated charts get an elongated convex boundary.
Ellipse fitEllipse(const std::vector<double>& x) {
  const size_t n = x.size() / 2;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) mx += x[2 * i], my += x[2 * i + 1];
  mx /= std::max<size_t>(1, n);
  my /= std::max<size_t>(1, n);
  double sxx = 0, sxy = 0, syy = 0;
  for (size_t i = 0; i < n; ++i) {
    double dx = x[2 * i] - mx, dy = x[2 * i + 1] - my;
    sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
  }
  double mean = (sxx + syy) / 2, rad = std::hypot((sxx - syy) / 2, sxy);
  double l1 = mean + rad, l2 = std::max(mean - rad, 1e-6 * l1);
  Ellipse e;
  e.angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
  e.ra = std::sqrt(l1 / l2);
  e.rb = 1;
  // Aspect ratios beyond this make Tutte's triangles as thin as the circle's would be in the other direction.
  e.ra = std::min(e.ra, 20.0);
  return e;
}

// Tutte embedding, outer loop on a circle by arc length (circumference = its surface length); other
// vertices (inner loops included) at the weighted mean of their neighbours.
bool tutteStart(const LocalChart& c, bool mean_value, const Ellipse& shape, std::vector<double>& x) {
  const size_t nv = c.vertices.size();
  const auto& loop = c.loops[c.outer_loop];
  if (loop.size() < 3) return false;
  std::vector<uint8_t> fixed(nv, 0);
  x.assign(2 * nv, 0);
  std::vector<double> cum(loop.size() + 1, 0);
  for (size_t i = 0; i < loop.size(); ++i)
    cum[i + 1] = cum[i] + length(c.positions[loop[(i + 1) % loop.size()]] - c.positions[loop[i]]);
  if (!(cum.back() > 0)) return false;
  // Arc length on the ellipse, sampled.
  constexpr int kSamples = 1024;
  std::vector<double> arc(kSamples + 1, 0);
  auto ellipse_point = [&](double th) { return Vec2{shape.ra * std::cos(th), shape.rb * std::sin(th)}; };
  for (int k = 0; k < kSamples; ++k) {
    Vec2 d = ellipse_point(2 * kPi * (k + 1) / kSamples) - ellipse_point(2 * kPi * k / kSamples);
    arc[k + 1] = arc[k] + std::sqrt(dot(d, d));
  }
  const double scale = cum.back() / arc.back(), ca = std::cos(shape.angle), sa = std::sin(shape.angle);
  for (size_t i = 0; i < loop.size(); ++i) {
    double target = arc.back() * cum[i] / cum.back();
    size_t k = std::min<size_t>(kSamples - 1, std::upper_bound(arc.begin(), arc.end(), target) - arc.begin() - 1);
    double frac = arc[k + 1] > arc[k] ? (target - arc[k]) / (arc[k + 1] - arc[k]) : 0;
    Vec2 p = ellipse_point(2 * kPi * (k + frac) / kSamples) * scale;
    x[2 * loop[i]] = ca * p.x - sa * p.y;
    x[2 * loop[i] + 1] = sa * p.x + ca * p.y;
    fixed[loop[i]] = 1;
  }
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(nv), 2);
  std::vector<double> diag(nv, 0);
  for (const Face& f : c.faces)
    for (int k = 0; k < 3; ++k) {
      uint32_t i = f[k], j = f[(k + 1) % 3], l = f[(k + 2) % 3];
      if (fixed[i]) continue;
      Vec3 dj = c.positions[j] - c.positions[i], dl = c.positions[l] - c.positions[i];
      double lj = length(dj), ll = length(dl);
      double wj = 1, wl = 1;
      if (mean_value) {
        if (!(lj > 0) || !(ll > 0)) return false;
        double ang = std::atan2(length(cross(dj, dl)), dot(dj, dl));
        double tn = std::tan(ang / 2);
        wj = tn / lj;
        wl = tn / ll;
      }
      // Each interior edge is seen from two faces: halve uniform weights so they sum to 1 per edge.
      if (!mean_value) wj = wl = 0.5;
      trip.emplace_back(i, j, -wj);
      trip.emplace_back(i, l, -wl);
      diag[i] += wj + wl;
    }
  for (uint32_t i = 0; i < nv; ++i) {
    if (fixed[i] || !(diag[i] > 0)) {
      trip.erase(
          std::remove_if(trip.begin(), trip.end(), [&](const auto& t) { return t.row() == static_cast<int>(i); }),
          trip.end());
      trip.emplace_back(i, i, 1.0);
      rhs(i, 0) = x[2 * i];
      rhs(i, 1) = x[2 * i + 1];
    } else {
      trip.emplace_back(i, i, diag[i]);
    }
  }
  Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(nv), static_cast<Eigen::Index>(nv));
  a.setFromTriplets(trip.begin(), trip.end());
  a.makeCompressed();
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(a);
  if (lu.info() != Eigen::Success) return false;
  Eigen::MatrixXd sol = lu.solve(rhs);
  if (!sol.allFinite()) return false;
  for (uint32_t i = 0; i < nv; ++i) {
    x[2 * i] = sol(i, 0);
    x[2 * i + 1] = sol(i, 1);
  }
  return true;
}

}  // namespace

bool startMap(const LocalChart& c, const std::vector<Frame>& frames, bool lscm_start, std::vector<double>& x,
              bool& from_lscm) {
  bool have_start = false;
  if (c.loops.empty()) return have_start;
  // Candidates: LSCM when injective; else (or when LSCM is far from isometric) Tutte on an ellipse with
  // LSCM's principal axes; Tutte on a circle, uniform weights last. The one of least stretch starts.
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> lscm, candidate;
  bool have_lscm = lscm_start && lscmStart(c, frames, lscm);
  if (have_lscm && injective(c, lscm)) {
    best = measureStretch(c.positions, toVec2(lscm), c.faces).l2;
    x = lscm;
    have_start = true;
    from_lscm = true;
  }
  if (!(best < kGoodStart)) {
    Ellipse shape = have_lscm ? fitEllipse(lscm) : Ellipse{};
    if (tutteStart(c, true, shape, candidate) && countFlips(c.faces, candidate.data()) == 0) {
      double l2 = measureStretch(c.positions, toVec2(candidate), c.faces).l2;
      if (l2 < best) {
        best = l2;
        x = candidate;
        have_start = true;
        from_lscm = false;
      }
    }
  }
  if (!have_start && tutteStart(c, true, Ellipse{}, x) && countFlips(c.faces, x.data()) == 0) have_start = true;
  if (!have_start && tutteStart(c, false, Ellipse{}, x) && countFlips(c.faces, x.data()) == 0) have_start = true;
  return have_start;
}

}  // namespace mcgim::detail
