// §4.2 stretch optimization: a projected Newton method on the chart's L2 stretch energy plus its boundary
// barrier, every step kept injective (see parametrize.cpp).
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "param_detail.h"

namespace mcgim::detail {
namespace {

// Boundary barrier reach ε as a fraction of the chart's mean boundary edge length, and its weight per pair as
// a multiple of the surface area per boundary edge (the stretch energy is about 2 per unit surface area).
constexpr double kBarrierReach = 1.0;
constexpr double kBarrierWeight = 1.0;

// Largest t with every triangle's uv orientation positive on [0, t) along x + t·dx (the first root of the
// quadratic det(t)), or +inf.
double maxStep(const LocalChart& c, const double* x, const double* dx) {
  double t_max = std::numeric_limits<double>::infinity();
  for (const Face& f : c.faces) {
    double ax = x[2 * f[1]] - x[2 * f[0]], ay = x[2 * f[1] + 1] - x[2 * f[0] + 1];
    double bx = x[2 * f[2]] - x[2 * f[0]], by = x[2 * f[2] + 1] - x[2 * f[0] + 1];
    double dax = dx[2 * f[1]] - dx[2 * f[0]], day = dx[2 * f[1] + 1] - dx[2 * f[0] + 1];
    double dbx = dx[2 * f[2]] - dx[2 * f[0]], dby = dx[2 * f[2] + 1] - dx[2 * f[0] + 1];
    double qa = dax * dby - day * dbx;
    double qb = ax * dby + dax * by - ay * dbx - day * bx;
    double qc = ax * by - ay * bx;
    double root = std::numeric_limits<double>::infinity();
    if (std::abs(qa) <= 1e-14 * (std::abs(qb) + std::abs(qc))) {
      if (qb < 0) root = -qc / qb;
    } else {
      double disc = qb * qb - 4 * qa * qc;
      if (disc >= 0) {
        double s = std::sqrt(disc);
        // Numerically stable roots.
        double q = -0.5 * (qb + (qb >= 0 ? s : -s));
        double r1 = q / qa, r2 = q != 0 ? qc / q : std::numeric_limits<double>::infinity();
        if (r1 > 0) root = std::min(root, r1);
        if (r2 > 0) root = std::min(root, r2);
      }
    }
    t_max = std::min(t_max, root);
  }
  return t_max;
}

// The projected Newton solver of one chart; the sparsity pattern and its symbolic factorization are reused.
class NewtonSolver {
 public:
  NewtonSolver(const LocalChart& c, const std::vector<Frame>& frames, const BoundaryBarrier& barrier)
      : c_(c), frames_(frames), barrier_(barrier) {
    const size_t n = 2 * c.vertices.size();
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(c.faces.size() * 21 + n);
    for (const Face& f : c.faces) {
      int dof[6];
      for (int m = 0; m < 3; ++m) dof[2 * m] = 2 * f[m], dof[2 * m + 1] = 2 * f[m] + 1;
      for (int p = 0; p < 6; ++p)
        for (int q = p; q < 6; ++q) trip.emplace_back(std::max(dof[p], dof[q]), std::min(dof[p], dof[q]), 0.0);
    }
    for (size_t i = 0; i < n; ++i) trip.emplace_back(static_cast<int>(i), static_cast<int>(i), 0.0);
    h_.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    h_.setFromTriplets(trip.begin(), trip.end());
    h_.makeCompressed();
    auto slot = [&](int row, int col) {
      const int* begin = h_.innerIndexPtr() + h_.outerIndexPtr()[col];
      const int* end = h_.innerIndexPtr() + h_.outerIndexPtr()[col + 1];
      return static_cast<int>(std::lower_bound(begin, end, row) - h_.innerIndexPtr());
    };
    slots_.resize(c.faces.size());
    for (size_t t = 0; t < c.faces.size(); ++t) {
      const Face& f = c.faces[t];
      int dof[6];
      for (int m = 0; m < 3; ++m) dof[2 * m] = 2 * f[m], dof[2 * m + 1] = 2 * f[m] + 1;
      int s = 0;
      for (int p = 0; p < 6; ++p)
        for (int q = p; q < 6; ++q) slots_[t][s++] = slot(std::max(dof[p], dof[q]), std::min(dof[p], dof[q]));
    }
    diag_.resize(n);
    for (size_t i = 0; i < n; ++i) diag_[i] = slot(static_cast<int>(i), static_cast<int>(i));
    uv_slot_.resize(c.vertices.size());
    for (size_t v = 0; v < c.vertices.size(); ++v)
      uv_slot_[v] = slot(static_cast<int>(2 * v + 1), static_cast<int>(2 * v));
    llt_.analyzePattern(h_);
  }

  // Gradient and PSD-projected Hessian of Σ A ψ plus the barrier, and the Newton step dx. Returns false when the
  // factorization fails.
  bool direction(const double* x, Eigen::VectorXd& grad, Eigen::VectorXd& dx) {
    const size_t n = 2 * c_.vertices.size();
    grad.setZero(static_cast<Eigen::Index>(n));
    double* hv = h_.valuePtr();
    std::fill(hv, hv + h_.nonZeros(), 0.0);
    double trace = 0;
    for (size_t t = 0; t < c_.faces.size(); ++t) {
      const Frame& fr = frames_[t];
      if (fr.area <= 0) continue;
      double local[21];
      addStretchDerivatives(fr, c_.faces[t], x, grad, local);
      for (int s = 0; s < 21; ++s) hv[slots_[t][s]] += local[s];
    }
    extra_.clear();
    barrier_.addDerivatives(x, grad, extra_);
    for (size_t i = 0; i < n; ++i) trace += hv[diag_[i]];
    // Regularization: the energy is invariant to translation (and nearly to rotation near the optimum).
    double reg = 1e-9 * trace / static_cast<double>(std::max<size_t>(1, n));
    return solve(grad, reg, dx);
  }

 private:
  // dx = −H⁻¹·grad for the assembled H (plus the barrier's couplings) regularized by reg·I, reg ×100 after each
  // failed factorization, 6 tries. Returns false when every try fails.
  bool solve(const Eigen::VectorXd& grad, double reg, Eigen::VectorXd& dx) {
    const size_t n = 2 * c_.vertices.size();
    double* hv = h_.valuePtr();
    // Barrier terms couple vertices the mesh does not: then the pattern changes and is analysed again.
    Eigen::SparseMatrix<double> extra;
    if (!extra_.empty()) {
      extra.resize(h_.rows(), h_.cols());
      extra.setFromTriplets(extra_.begin(), extra_.end());
    }
    for (int attempt = 0; attempt < 6; ++attempt) {
      for (size_t i = 0; i < n; ++i) hv[diag_[i]] += reg;
      if (extra_.empty()) {
        llt_.factorize(h_);
        if (llt_.info() == Eigen::Success) {
          dx = llt_.solve(-grad);
          if (dx.allFinite()) return true;
        }
      } else {
        // A new fill-reducing ordering: reusing the mesh's lets the cross-boundary couplings fill in badly.
        Eigen::SparseMatrix<double> full = h_ + extra;
        // The contact set changes slowly: keep the symbolic analysis while the pattern is the same.
        std::vector<int> pattern(full.outerIndexPtr(), full.outerIndexPtr() + full.outerSize() + 1);
        pattern.insert(pattern.end(), full.innerIndexPtr(), full.innerIndexPtr() + full.nonZeros());
        if (pattern != contact_pattern_) {
          contact_llt_.analyzePattern(full);
          contact_pattern_ = std::move(pattern);
        }
        contact_llt_.factorize(full);
        if (contact_llt_.info() == Eigen::Success) {
          dx = contact_llt_.solve(-grad);
          if (dx.allFinite()) return true;
        }
      }
      reg *= 100;
    }
    return false;
  }

  const LocalChart& c_;
  const std::vector<Frame>& frames_;
  const BoundaryBarrier& barrier_;
  Eigen::SparseMatrix<double> h_;
  std::vector<int> uv_slot_;
  std::vector<std::array<int, 21>> slots_;
  std::vector<int> diag_;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt_, contact_llt_;
  std::vector<int> contact_pattern_;
  std::vector<Eigen::Triplet<double>> extra_;
};

// Scales x about the origin so its uv area is `surface_area` (the optimal scale's order of magnitude, so the
// barrier's reach is in surface units); x unchanged when either area is not positive.
void scaleToSurfaceArea(const LocalChart& c, double surface_area, std::vector<double>& x) {
  double uv_area = 0;
  for (const Face& f : c.faces) uv_area += 0.5 * uvCross(f, x.data());
  if (uv_area > 0 && surface_area > 0)
    for (double& v : x) v *= std::sqrt(surface_area / uv_area);
}

// The chart's boundary barrier: reach kBarrierReach × the mean boundary edge length, weight kBarrierWeight × the
// surface area per boundary edge.
BoundaryBarrier makeBarrier(const LocalChart& c, double surface_area) {
  double boundary_length = 0;
  size_t boundary_edges = 0;
  for (const auto& loop : c.loops)
    for (size_t i = 0; i < loop.size(); ++i, ++boundary_edges)
      boundary_length += length(c.positions[loop[(i + 1) % loop.size()]] - c.positions[loop[i]]);
  const double eps = kBarrierReach * boundary_length / static_cast<double>(std::max<size_t>(1, boundary_edges));
  return BoundaryBarrier(c, eps,
                         kBarrierWeight * surface_area / static_cast<double>(std::max<size_t>(1, boundary_edges)));
}

}  // namespace

NewtonStats minimizeStretch(const LocalChart& c, const std::vector<Frame>& frames, double surface_area,
                            const ParametrizeOptions& options, std::vector<double>& x) {
  NewtonStats stats;
  scaleToSurfaceArea(c, surface_area, x);
  const BoundaryBarrier barrier = makeBarrier(c, surface_area);
  auto total_energy = [&](const double* y) {
    double e = stretchEnergy(c, frames, y);
    return std::isfinite(e) ? e + barrier.energy(y) : e;
  };
  NewtonSolver solver(c, frames, barrier);
  Eigen::VectorXd grad, dx;
  double f = total_energy(x.data());
  std::vector<double> trial(x.size());
  for (int it = 0; it < options.max_iterations && std::isfinite(f); ++it) {
    if (!solver.direction(x.data(), grad, dx)) break;
    double slope = grad.dot(dx);
    if (!(slope < 0) || -slope < options.tolerance * 1e-3 * f) break;
    double t_flip = maxStep(c, x.data(), dx.data());
    double t = std::min(1.0, 0.8 * t_flip);
    double t_contact = barrier.contactStep(x.data(), dx.data(), t / 0.8);
    if (t_contact < t / 0.8) {
      t = 0.8 * t_contact;
      stats.capped = true;
    }
    bool accepted = false;
    double f_new = f;
    while (t > 1e-12) {
      for (size_t i = 0; i < x.size(); ++i) trial[i] = x[i] + t * dx[i];
      f_new = total_energy(trial.data());
      if (f_new <= f + 1e-4 * t * slope) {
        if (boundaryCrossings(c.loops, trial.data()) == 0 &&
            angleViolations(c.faces, c.on_boundary, trial.data(), false) == 0) {
          accepted = true;
          break;
        }
        stats.capped = true;
      }
      t *= 0.5;
    }
    if (!accepted) break;
    x.swap(trial);
    stats.iterations = it + 1;
    double decrease = (f - f_new) / f;
    f = f_new;
    if (decrease < options.tolerance) break;
  }
  return stats;
}

}  // namespace mcgim::detail
