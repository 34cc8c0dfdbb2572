// Internals shared by the files of §4.2 chart parametrization (parametrize.cpp, param_local_chart.cpp,
// param_stretch.cpp, param_injectivity.cpp, param_start.cpp, param_barrier.cpp, param_newton.cpp);
// parametrize.h is the stage's API. A chart's uv map is a flat array x: vertex v at (x[2v], x[2v+1]).
#pragma once

#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <numbers>
#include <vector>

#include "parametrize.h"

namespace mcgim::detail {

inline constexpr double kPi = std::numbers::pi;

// ---- param_local_chart.cpp ----

// One chart as its own small mesh. Local vertices are fans of chart corners joined across chart-interior
// edges, so a chart that touches itself at a vertex gets two local copies of that vertex.
struct LocalChart {
  std::vector<uint32_t> vertices;  // mesh vertex of each local vertex
  std::vector<Face> faces;
  std::vector<Vec3> positions;
  std::vector<std::vector<uint32_t>> loops;  // boundary loops as local vertices, chart on the left
  std::vector<uint8_t> on_boundary;
  size_t outer_loop = 0;  // the longest loop (surface length)
};

// Boundary loops of a face set over `vertex_count` vertices: halfedges without an opposite halfedge, chained.
std::vector<std::vector<uint32_t>> boundaryLoops(const std::vector<Face>& faces, size_t vertex_count);
// The chart's local mesh, its boundary loops and outer loop.
LocalChart makeLocalChart(const Mesh& mesh, const Chart& chart);

// ---- param_stretch.cpp: the stretch energy (see parametrize.cpp). ----

// Per triangle: surface area and the coefficients of J = dUV/dX (X: an isometric 2D frame of the triangle):
// J[r][c] = Σ_m g[m][c] · uv_m[r].
struct Frame {
  double area = 0;
  double g[3][2] = {};
};

// Per-triangle frames of a chart; triangles of (numerically) zero area get area 0 and carry no energy.
std::vector<Frame> makeFrames(const LocalChart& c);

struct Jac {
  double a, b, c, d;  // [[a, b], [c, d]]
};

// The triangle's Jacobian at x.
inline Jac jacobian(const Frame& fr, const Face& f, const double* x) {
  Jac j{0, 0, 0, 0};
  for (int m = 0; m < 3; ++m) {
    double u = x[2 * f[m]], v = x[2 * f[m] + 1];
    j.a += fr.g[m][0] * u;
    j.b += fr.g[m][1] * u;
    j.c += fr.g[m][0] * v;
    j.d += fr.g[m][1] * v;
  }
  return j;
}

// Twice the signed uv area of the triangle at x.
inline double uvCross(const Face& f, const double* x) {
  double ax = x[2 * f[1]] - x[2 * f[0]], ay = x[2 * f[1] + 1] - x[2 * f[0] + 1];
  double bx = x[2 * f[2]] - x[2 * f[0]], by = x[2 * f[2] + 1] - x[2 * f[0] + 1];
  return ax * by - ay * bx;
}

// Σ A ψ over the chart's triangles at x; +inf when a triangle's uv orientation is not positive.
double stretchEnergy(const LocalChart& c, const std::vector<Frame>& frames, const double* x);
// Adds the gradient of A·ψ of one triangle (area > 0, positive at x) to grad and writes its Hessian, projected
// to positive semi-definite from the analytic eigensystem of ψ, to local: the upper triangle of the 6×6 over
// (u0, v0, u1, v1, u2, v2), row by row.
void addStretchDerivatives(const Frame& fr, const Face& f, const double* x, Eigen::VectorXd& grad, double local[21]);
// The uv of a flat map x.
std::vector<Vec2> toVec2(const std::vector<double>& x);

// ---- param_injectivity.cpp ----

// Boundary self-contact of one chart's uv: pairs of boundary edges that touch or cross (non-adjacent, or
// adjacent and folded onto each other), via a uniform grid over the boundary edges.
size_t boundaryCrossings(const std::vector<std::vector<uint32_t>>& loops, const double* x);
// Vertices whose uv angle sum is >= 2π on the boundary, or not 2π inside (checked only when `interior`).
size_t angleViolations(const std::vector<Face>& faces, const std::vector<uint8_t>& on_boundary, const double* x,
                       bool interior);
// Triangles whose uv orientation at x is not positive.
size_t countFlips(const std::vector<Face>& faces, const double* x);
// No flip, no boundary crossing and every uv angle sum right (the full injectivity check).
bool injective(const LocalChart& c, const std::vector<double>& x);

// ---- param_barrier.cpp ----

// Boundary barrier (after Smith and Schaefer 2015): for a boundary vertex p closer than ε to a boundary edge
// (a, b) that neither contains p nor its loop neighbours, w·(ε/d − 1)². It lets the boundary slide along
// itself instead of stalling the line search at contact. Candidates come from a uniform grid of cell ≥ ε.
class BoundaryBarrier {
 public:
  // Over the chart's boundary loops, with reach ε = eps and weight w = weight.
  BoundaryBarrier(const LocalChart& c, double eps, double weight);

  // Continuous collision check along x + t·dx, t in [0, t_limit]: the first t at which a boundary vertex meets
  // a boundary edge not containing it, or two consecutive boundary edges fold onto each other (both are the
  // zeros of a quadratic cross product). Returns t_limit when nothing meets.
  double contactStep(const double* x, const double* dx, double t_limit) const;
  // The barrier energy at x (pairs and corners).
  double energy(const double* x) const;
  // Adds the gradient to grad and appends each term's Gauss-Newton Hessian E''·∇d∇dᵀ, lower triangle, to hessian.
  void addDerivatives(const double* x, Eigen::VectorXd& grad, std::vector<Eigen::Triplet<double>>& hessian) const;

 private:
  // fn(p, a, b, d, grad[6] of d with respect to (p, a, b)) for every active pair.
  template <class Fn>
  void forPairs(const double* x, Fn&& fn) const;
  // fn(p, exterior angle, grad[6] of it with respect to (p, prev, next)) for boundary vertices whose exterior
  // angle 2π − Σ uv angles is below kAngleReach (valid while the vertex's angle sum is below 2π).
  template <class Fn>
  void forCorners(const double* x, Fn&& fn) const;

  static constexpr uint32_t kNone = 0xFFFFFFFFu;
  double eps_, weight_;
  std::vector<std::array<uint32_t, 2>> segs_;
  std::vector<uint32_t> verts_, prev_, next_;
};

// ---- param_start.cpp ----

// The start map x of a chart (see parametrize.cpp): LSCM when `lscm_start` and injective, or a flip-free Tutte
// embedding, the one of least stretch. False when the chart has no boundary or no candidate is flip-free (x then
// holds the last attempt, possibly nothing). from_lscm: whether LSCM was taken.
bool startMap(const LocalChart& c, const std::vector<Frame>& frames, bool lscm_start, std::vector<double>& x,
              bool& from_lscm);

// ---- param_newton.cpp ----

struct NewtonStats {
  int iterations = 0;   // Newton steps taken
  bool capped = false;  // a step was shortened to keep the boundary from self-intersecting
};
// Minimizes the chart's stretch energy plus the boundary barrier from the injective map x, scaled first to
// uv area = surface_area: projected Newton steps, each the longest (at most 1, 0.8 of the way to the first flip
// or boundary contact, then halved) with sufficient decrease and no boundary crossing or angle-sum violation;
// up to options.max_iterations steps, stopping below options.tolerance. x ends at the last accepted step.
NewtonStats minimizeStretch(const LocalChart& c, const std::vector<Frame>& frames, double surface_area,
                            const ParametrizeOptions& options, std::vector<double>& x);

}  // namespace mcgim::detail
