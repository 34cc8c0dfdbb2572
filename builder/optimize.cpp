// §4.6 Geometry image optimization, after Hoppe et al. 1993: E(x) = Σ_i d²(p_i, M(x)) + ρ Σ_j d²(x_j, R)
// + μ Σ_e θ_e^p, with p_i a dense area-uniform point set of the reference R, M(x) the §3 reconstruction of
// the sample positions x (its diagonals chosen by the shorter-diagonal rule), θ_e the dihedral angles of
// its edges, and the ρ term (an addition to the paper) pulling vertices no p_i reaches back onto R; plus the
// orientation and alignment terms on the §3 sample normals (additions too; see Orientation below).
//
// Outer iterations (Hoppe's alternation): freeze the triangulation and the closest-point projections
// (face + barycentrics) of the p_i, and minimize the frozen energy — quadratic fit plus the exact dihedral
// term — by nonlinear conjugate gradients (Polak–Ribière+, the paper's solver) preconditioned by the
// diagonal of a Gauss–Newton Hessian. Then re-choose the diagonals (§3), re-project and evaluate the true
// energy; a step that raises it is halved until it does not, so the reported energy never increases.
//
// One variable per unified cluster (§4.5), so the zipper survives bit for bit; clusters with a sample on
// the mesh boundary are held fixed, so open boundaries stay where sampling put them.
#include "optimize.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "bvh.h"
#include "metrics.h"
#include "parallel.h"
#include "reconstruct.h"

namespace mcgim {
namespace {

constexpr uint32_t kNone = Topology::kNone;
// Chunk of points per parallel task (sums combine in chunk order: deterministic for any thread count).
constexpr size_t kChunk = 8192;
// Armijo sufficient-decrease constant and the number of step halvings of the line searches.
constexpr double kArmijo = 1e-4;
constexpr int kLineSearchHalvings = 20;
constexpr int kOuterBacktracks = 4;
// A hinge whose triangle has |N|² below this fraction of |e|⁴ (a near-zero angle) contributes no gradient.
constexpr double kDegenerateHinge = 1e-20;
// Inner iterations stop when the frozen energy falls by less than this fraction per iteration.
constexpr double kInnerTolerance = 1e-7;
// The alignment term skips samples whose closest reference face has a vertex normal more than 30° off (creases).
const double kAlignmentCos = std::cos(std::numbers::pi / 6);

struct Hinge {
  uint32_t a, b, c, d;  // edge a→b in triangle (a, b, c); its twin b→a in (b, a, d)
};

// Per variable j, the slots [offset[j], offset[j+1]) of `entry`: item·R + role of every (item, role) naming j,
// in increasing order (R roles per item). A parallel gather over variables along these lists adds each
// variable's terms in the order a serial scatter over the items would, so the sums are the same bit for bit.
struct Incidence {
  std::vector<uint32_t> offset, entry;
};

// `items` items of R roles each, role k of item i naming the variable of(i, k) (kNone: none); `variables`
// bounds every variable named. A counting sort.
template <uint32_t R, class Of>
Incidence incidence(size_t items, size_t variables, Of of) {
  Incidence inc;
  inc.offset.assign(variables + 1, 0);
  for (size_t i = 0; i < items; ++i)
    for (uint32_t k = 0; k < R; ++k)
      if (uint32_t v = of(i, k); v != kNone) ++inc.offset[v + 1];
  for (size_t j = 0; j < variables; ++j) inc.offset[j + 1] += inc.offset[j];
  inc.entry.resize(inc.offset[variables]);
  std::vector<uint32_t> fill(inc.offset.begin(), inc.offset.end() - 1);
  for (size_t i = 0; i < items; ++i)
    for (uint32_t k = 0; k < R; ++k)
      if (uint32_t v = of(i, k); v != kNone) inc.entry[fill[v]++] = uint32_t(R * i + k);
  return inc;
}

// The §3 triangulation of the current positions in variable indices, and its interior edges.
struct Triangulation {
  std::vector<Face> triangles;
  std::vector<Hinge> hinges;
  Incidence hinge_vars;   // role k of hinge i: a, b, c, d
  Incidence corner_vars;  // role k of triangle i: its corner k
  // The variables on edges with more than two distinct triangles, in increasing order (nonManifoldVariables
  // when no two variables share a position).
  std::vector<uint32_t> nonmanifold;
};

// Frozen closest-point projections of the reference points onto a triangulation.
struct Projections {
  std::vector<uint32_t> face;  // per point: its triangle (of the triangulation projected onto)
  // Per point: the barycentric weights u, v of its triangle's corners 1 and 2 (corner 0's: weight(i, 0)).
  std::vector<std::array<float, 2>> uv;  // float: a weight's rounding moves the point by 1e-7 of an edge
  double weight(size_t i, uint32_t k) const {
    return k == 0 ? 1 - double(uv[i][0]) - double(uv[i][1]) : double(uv[i][k - 1]);
  }
  double distance2 = 0;  // Σ d² at the positions it was computed for
  // Per variable: its closest point on the reference and that point's reference face, and Σ of those squared
  // distances.
  std::vector<Vec3> anchor;
  std::vector<uint32_t> anchor_face;
  double anchor_distance2 = 0;
};

// The §3 normal stencil of one defined sample: its variable and those of its right, left, up and down
// neighbours, the sample's own where a neighbour is undefined (as sampleNormal reads them).
struct NormalStencil {
  uint32_t p, r, l, u, d;
  Vec3 n;  // the reference's interpolated unit normal at the closest point of the sample's input position
  // Whether the alignment term applies: the vertex normals of the closest face are all within 30° of the
  // face's own (at a crease they average the two sides, and aligning to them would round the crease).
  bool smooth = false;
};

// Orientation term (beyond the paper, §4.6 "to keep the mesh from folding over" applied to the §3 sample
// normals): a stencil whose central differences a = x_r − x_l, b = x_u − x_d turn against the reference,
// f = (a × b)·n below tau·A (n the stencil's reference normal, A the mean squared hinge length), costs
// kappa·(f/A − tau)². Zippering snaps boundary samples onto the cut-paths, past their interior neighbours
// where the boundary runs diagonally to the grid, and their normals come out flipped although every triangle
// keeps its orientation; the fit and smoothness terms are blind to it (sliding along the surface costs them
// nothing).
//
// Alignment (beyond the paper): kappa_align·|t|²/A², t = a × b − ((a × b)·n) n the part of the stencil's
// unnormalized normal across the reference normal. The fit term leaves samples free to slide along the
// surface; sliding makes the grid uneven, and central differences over an uneven grid tilt, so without it
// the refit loses normal accuracy where it gains distance.
struct Orientation {
  const std::vector<NormalStencil>* stencils = nullptr;
  const Incidence* stencil_vars = nullptr;  // role k of stencil i: r, l, u, d
  double kappa = 0, inv_area = 0, tau = 0;
  double kappa_align = 0;

  // Σ kappa·h² + kappa_align·|t|²/A², h = min(0, f/A − tau); with `gradient`, adds its gradient and
  // Gauss–Newton diagonal.
  double evaluate(const std::vector<Vec3>& x, std::vector<Vec3>* gradient, std::vector<double>* diagonal) const {
    if (!stencils || !(kappa > 0 || kappa_align > 0)) return 0;
    const double inv_area2 = inv_area * inv_area;
    const std::vector<NormalStencil>& st = *stencils;
    constexpr size_t kStencilChunk = 8192;
    std::vector<double> partial((st.size() + kStencilChunk - 1) / kStencilChunk, 0.0);
    std::vector<double> active(gradient ? st.size() : 0, 0.0);
    parallelChunks(st.size(), kStencilChunk, [&](size_t begin, size_t end) {
      double sum = 0;
      for (size_t i = begin; i < end; ++i) {
        const NormalStencil& t = st[i];
        const Vec3 a = x[t.r] - x[t.l], b = x[t.u] - x[t.d];
        const Vec3 m = cross(a, b);
        const double mn = dot(m, t.n);
        const double h = kappa > 0 ? std::min(0.0, mn * inv_area - tau) : 0.0;
        sum += kappa * h * h + (t.smooth ? kappa_align * length2(m - t.n * mn) * inv_area2 : 0.0);
        if (gradient) active[i] = h;
      }
      partial[begin / kStencilChunk] = sum;
    });
    double sum = 0;
    for (double v : partial) sum += v;
    if (!gradient) return sum;
    // Per stencil its gradient with respect to a and b and their diagonals (in parallel), then gathered per
    // variable: + for r and u, − for l and d.
    std::vector<std::array<Vec3, 2>> g(st.size());
    std::vector<std::array<double, 2>> dg(st.size());
    std::vector<uint8_t> contributes(st.size(), 0);
    parallelChunks(st.size(), kStencilChunk, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        const NormalStencil& t = st[i];
        const bool align = t.smooth && kappa_align > 0;
        if (active[i] == 0 && !align) continue;
        contributes[i] = 1;
        const Vec3& n = t.n;
        const Vec3 a = x[t.r] - x[t.l], b = x[t.u] - x[t.d];
        Vec3 ga, gb;
        double da = 0, db = 0;
        if (active[i] != 0) {
          // ∂f/∂x_r = b × n = −∂f/∂x_l, ∂f/∂x_u = n × a = −∂f/∂x_d.
          const Vec3 fa = cross(b, n) * inv_area, fb = cross(n, a) * inv_area;
          const double c = 2 * kappa * active[i];
          ga += fa * c;
          gb += fb * c;
          da += 2 * kappa * length2(fa);
          db += 2 * kappa * length2(fb);
        }
        if (align) {
          // ∂|t|²/∂a = 2 b × t, ∂|t|²/∂b = 2 t × a (t's projection is idempotent).
          const Vec3 m = cross(a, b);
          const Vec3 tm = m - n * dot(m, n);
          const double c = 2 * kappa_align * inv_area2;
          ga += cross(b, tm) * c;
          gb += cross(tm, a) * c;
          da += c * length2(b);
          db += c * length2(a);
        }
        g[i] = {ga, gb};
        dg[i] = {da, db};
      }
    });
    const Incidence& inc = *stencil_vars;
    parallelChunks(std::min(x.size(), inc.offset.size() - 1), 4096, [&](size_t begin, size_t end) {
      for (size_t j = begin; j < end; ++j)
        for (uint32_t e = inc.offset[j]; e < inc.offset[j + 1]; ++e) {
          const uint32_t i = inc.entry[e] / 4, role = inc.entry[e] % 4;
          if (!contributes[i]) continue;
          const Vec3 v = g[i][role / 2];
          if (role % 2 == 0)
            (*gradient)[j] += v;
          else
            (*gradient)[j] -= v;
          if (diagonal) (*diagonal)[j] += dg[i][role / 2];
        }
    });
    return sum;
  }
};

// The reverse (approx → reference) vertex term: closest reference points of the variables, each query seeded
// by hint_face (the previous anchors' faces), else by the previous variable's (closestPointsHinted).
void anchorVariables(const Bvh& reference, const std::vector<Vec3>& x, const std::vector<uint32_t>& hint_face,
                     Projections& p) {
  p.anchor.resize(x.size());
  p.anchor_face.resize(x.size());
  std::vector<double> partial((x.size() + kChunk - 1) / kChunk, 0.0);
  parallelChunks(x.size(), kChunk, [&](size_t begin, size_t end) {
    std::vector<uint32_t> hints(end - begin, kNone);
    for (size_t j = begin; j < std::min(end, hint_face.size()); ++j) hints[j - begin] = hint_face[j];
    std::vector<ClosestPoint> cps(end - begin);
    closestPointsHinted(reference, x.data() + begin, hints.data(), end - begin, cps.data());
    double sum = 0;
    for (size_t j = begin; j < end; ++j) {
      const ClosestPoint& cp = cps[j - begin];
      p.anchor[j] = cp.point;
      p.anchor_face[j] = cp.face;
      sum += cp.distance2;
    }
    partial[begin / kChunk] = sum;
  });
  p.anchor_distance2 = 0;
  for (double v : partial) p.anchor_distance2 += v;
}

Vec3 toVec(const Float3& f) { return {double(f[0]), double(f[1]), double(f[2])}; }
Float3 toFloat(Vec3 v) { return {float(v.x), float(v.y), float(v.z)}; }

// Positions as the MCGIM stores them (float).
void roundToFloat(std::vector<Vec3>& xs) {
  for (Vec3& v : xs) v = toVec(toFloat(v));
}

// The variables' positions xs written into their samples of `image`.
void writeBack(const std::vector<uint32_t>& sample_var, const std::vector<Vec3>& xs, GeometryImage& image) {
  for (size_t s = 0; s < image.size(); ++s)
    if (sample_var[s] != kNone) image.position[s] = toFloat(xs[sample_var[s]]);
}

Triangulation triangulate(const GeometryImage& image, const std::vector<uint32_t>& sample_var) {
  Triangulation t;
  for (int y = 0; y + 1 < image.height; ++y)
    for (int x = 0; x + 1 < image.width; ++x) {
      std::array<Face, 2> quad;
      int n = quadTriangles(image, x, y, quad);
      for (int k = 0; k < n; ++k) {
        Face f{sample_var[quad[k][0]], sample_var[quad[k][1]], sample_var[quad[k][2]]};
        // Triangles that unification collapsed (a repeated cluster) have no area and no hinges.
        if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
        t.triangles.push_back(f);
      }
    }
  // Interior edges: exactly two triangles, traversing the edge in opposite directions.
  struct EdgeRef {
    uint32_t lo, hi, tri, k;
  };
  std::vector<EdgeRef> edges;
  edges.reserve(3 * t.triangles.size());
  for (uint32_t i = 0; i < t.triangles.size(); ++i)
    for (uint32_t k = 0; k < 3; ++k) {
      uint32_t u = t.triangles[i][k], v = t.triangles[i][(k + 1) % 3];
      edges.push_back({std::min(u, v), std::max(u, v), i, k});
    }
  // The key is unique (tri, k), so the order is the same whatever the sort and thread count.
  tbb::parallel_sort(edges.begin(), edges.end(), [](const EdgeRef& p, const EdgeRef& q) {
    return std::tie(p.lo, p.hi, p.tri, p.k) < std::tie(q.lo, q.hi, q.tri, q.k);
  });
  std::vector<uint8_t> on_nonmanifold;
  std::vector<Face> around;  // the distinct triangles (rotated to start at their least variable) of one edge
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    if (j - i > 2) {
      around.clear();
      for (size_t e = i; e < j; ++e) {
        Face f = t.triangles[edges[e].tri];
        std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
        around.push_back(f);
      }
      std::sort(around.begin(), around.end());
      around.erase(std::unique(around.begin(), around.end()), around.end());
      if (around.size() > 2)
        for (const Face& f : around)
          for (uint32_t v : f) {
            if (on_nonmanifold.size() <= v) on_nonmanifold.resize(size_t(v) + 1, 0);
            on_nonmanifold[v] = 1;
          }
    }
    if (j - i == 2) {
      const Face& f = t.triangles[edges[i].tri];
      const Face& g = t.triangles[edges[i + 1].tri];
      uint32_t a = f[edges[i].k], b = f[(edges[i].k + 1) % 3], c = f[(edges[i].k + 2) % 3];
      uint32_t ga = g[edges[i + 1].k], gb = g[(edges[i + 1].k + 1) % 3], d = g[(edges[i + 1].k + 2) % 3];
      if (ga == b && gb == a && c != d) t.hinges.push_back({a, b, c, d});
    }
    i = j;
  }
  for (uint32_t v = 0; v < on_nonmanifold.size(); ++v)
    if (on_nonmanifold[v]) t.nonmanifold.push_back(v);
  uint32_t variables = 0;
  for (const Face& f : t.triangles) variables = std::max({variables, f[0] + 1, f[1] + 1, f[2] + 1});
  t.hinge_vars = incidence<4>(t.hinges.size(), variables, [&](size_t i, uint32_t k) {
    const Hinge& h = t.hinges[i];
    return k == 0 ? h.a : k == 1 ? h.b : k == 2 ? h.c : h.d;
  });
  t.corner_vars = incidence<3>(t.triangles.size(), variables, [&](size_t i, uint32_t k) { return t.triangles[i][k]; });
  return t;
}

// Exact closest points of `points` on t at positions x, seeded by hint_face. `bvh` is refit to t and x when
// it was built over as many triangles (else built anew).
Projections project(const Triangulation& t, const std::vector<Vec3>& x, const std::vector<Vec3>& points,
                    const std::vector<uint32_t>& hint_face, Bvh& bvh) {
  Projections p;
  size_t n = points.size();
  p.face.resize(n);
  p.uv.resize(n);
  if (!refitBvh(bvh, x, t.triangles)) bvh = buildBvh(x, t.triangles);
  std::vector<double> partial((n + kChunk - 1) / kChunk, 0.0);
  parallelChunks(n, kChunk, [&](size_t begin, size_t end) {
    std::vector<uint32_t> hints(end - begin, kNone);
    for (size_t i = begin; i < end; ++i)
      if (i < hint_face.size() && hint_face[i] < t.triangles.size()) hints[i - begin] = hint_face[i];
    std::vector<ClosestPoint> cps(end - begin);
    closestPointsHinted(bvh, points.data() + begin, hints.data(), end - begin, cps.data());
    double sum = 0;
    for (size_t i = begin; i < end; ++i) {
      const ClosestPoint& cp = cps[i - begin];
      p.face[i] = cp.face;
      p.uv[i] = {float(cp.u), float(cp.v)};
      sum += cp.distance2;
    }
    partial[begin / kChunk] = sum;
  });
  for (double s : partial) p.distance2 += s;
  return p;
}

double powInt(double x, int p) {
  double r = 1;
  for (int k = 0; k < p; ++k) r *= x;
  return r;
}

// Per hinge: ∂θ at its first three variables (the fourth's is minus their sum: θ is invariant to translation)
// and the two coefficients (smoothness's scratch, reused across calls).
struct HingeScratch {
  std::vector<std::array<Vec3, 3>> grad;
  std::vector<std::array<double, 2>> coef;
};

// θ_e^p summed over the hinges, and (when `gradient`) its gradient scaled by mu added to *gradient, and
// the Gauss–Newton diagonal mu·p(p−1)θ^(p−2)|∂θ|² added to *diagonal. Hinges are evaluated in parallel
// chunks, sums combined in chunk order, and the gradient gathered per variable in hinge order
// (Triangulation::hinge_vars): deterministic for any thread count.
double smoothness(const Triangulation& t, const std::vector<Vec3>& x, int p, double mu, std::vector<Vec3>* gradient,
                  std::vector<double>* diagonal, HingeScratch* scratch = nullptr) {
  size_t n = t.hinges.size();
  constexpr size_t kHingeChunk = 4096;
  std::vector<double> partial((n + kHingeChunk - 1) / kHingeChunk, 0.0);
  HingeScratch local;
  HingeScratch& buffers = scratch ? *scratch : local;
  // Every hinge's entries are written below before they are read: growing keeps old values, no clearing.
  if (gradient) {
    buffers.grad.resize(n);
    buffers.coef.resize(n);
  }
  std::vector<std::array<Vec3, 3>>& grad = buffers.grad;
  std::vector<std::array<double, 2>>& coef = buffers.coef;
  parallelChunks(n, kHingeChunk, [&](size_t begin, size_t end) {
    double sum = 0;
    std::array<Vec3, 4> d;
    for (size_t i = begin; i < end; ++i) {
      const Hinge& h = t.hinges[i];
      double theta = dihedralAngle(x[h.a], x[h.b], x[h.c], x[h.d], gradient ? &d : nullptr);
      if (gradient) grad[i] = {d[0], d[1], d[2]};
      double at = std::abs(theta);
      double at2 = powInt(at, p - 2);
      sum += at2 * at * at;
      if (gradient) coef[i] = {mu * p * at2 * theta, mu * p * (p - 1) * at2};
    }
    partial[begin / kHingeChunk] = sum;
  });
  double sum = 0;
  for (double v : partial) sum += v;
  if (gradient) {
    const Incidence& inc = t.hinge_vars;
    parallelChunks(std::min(x.size(), inc.offset.size() - 1), 4096, [&](size_t begin, size_t end) {
      for (size_t j = begin; j < end; ++j)
        for (uint32_t e = inc.offset[j]; e < inc.offset[j + 1]; ++e) {
          const uint32_t i = inc.entry[e] / 4;
          const uint32_t k = inc.entry[e] % 4;
          const std::array<Vec3, 3>& gi = grad[i];
          const Vec3 g = k < 3 ? gi[k] : -(gi[0] + gi[1] + gi[2]);
          (*gradient)[j] += g * coef[i][0];
          if (diagonal) (*diagonal)[j] += coef[i][1] * length2(g);
        }
    });
  }
  return sum;
}

// The fit term Σ_i |Σ_k w_ik x_k − p_i|² on frozen projections as a quadratic in δ = x − x0, x0 the positions
// the points were projected at: per triangle t, E_t = e_t + 2 Σ_k g_tk·δ_k + Σ_kl a_tkl δ_k·δ_l with
// e_t = Σ |r_i|², g_tk = Σ w_ik r_i and a_tkl = Σ w_ik w_il over its points, r_i the residuals at x0. Exact for
// every x, and one evaluation costs O(triangles), not O(points). Its Gauss–Newton diagonal 2 Σ a_tkk is constant.
struct FitQuadratic {
  const std::vector<Vec3>* x0 = nullptr;  // the positions the points were projected at (they outlive it)
  std::vector<std::array<double, 6>> a;   // a_t00, a_t11, a_t22, a_t01, a_t12, a_t20
  std::vector<std::array<Vec3, 3>> g;
  std::vector<uint8_t> has_points;  // per triangle: whether any point projects to it
  std::vector<double> e_partial;    // Σ e_t per chunk of kTriangleChunk triangles
  std::vector<double> diagonal;     // per variable
};

constexpr size_t kTriangleChunk = 4096;

// The points grouped by face: face f's are point_of[offset[f], offset[f + 1]), in index order. A counting sort
// whose blocks of points count and scatter side by side (one result for any number of blocks).
void pointsByFace(const std::vector<uint32_t>& face, size_t faces, std::vector<uint32_t>& offset,
                  std::vector<uint32_t>& point_of) {
  const size_t n = face.size();
  const size_t blocks =
      std::clamp<size_t>(size_t(activeThreads()), 1, std::max<size_t>(1, std::min<size_t>(8, n / kChunk)));
  const size_t per_block = (n + blocks - 1) / blocks;
  std::vector<std::vector<uint32_t>> cursor(blocks, std::vector<uint32_t>(faces, 0));
  parallelFor(blocks, [&](size_t b) {
    for (size_t i = b * per_block; i < std::min(n, (b + 1) * per_block); ++i) ++cursor[b][face[i]];
  });
  offset.assign(faces + 1, 0);
  uint32_t running = 0;
  for (size_t f = 0; f < faces; ++f) {
    offset[f] = running;
    for (size_t b = 0; b < blocks; ++b) {
      const uint32_t c = cursor[b][f];
      cursor[b][f] = running;
      running += c;
    }
  }
  offset[faces] = running;
  point_of.resize(n);
  parallelFor(blocks, [&](size_t b) {
    for (size_t i = b * per_block; i < std::min(n, (b + 1) * per_block); ++i)
      point_of[cursor[b][face[i]]++] = uint32_t(i);
  });
}

// The quadratic of the points projected by `proj` onto t at positions x0. Each triangle sums its points in index
// order and chunks combine in order: the same bits for any thread count.
FitQuadratic fitQuadratic(const Triangulation& t, const Projections& proj, const std::vector<Vec3>& points,
                          const std::vector<Vec3>& x0) {
  FitQuadratic q;
  q.x0 = &x0;
  const size_t nt = t.triangles.size();
  std::vector<uint32_t> offset, point_of;
  pointsByFace(proj.face, nt, offset, point_of);
  q.a.assign(nt, {});
  q.g.assign(nt, {});
  q.has_points.assign(nt, 0);
  q.e_partial.assign((nt + kTriangleChunk - 1) / kTriangleChunk, 0.0);
  parallelChunks(nt, kTriangleChunk, [&](size_t begin, size_t end) {
    double sum = 0;
    for (size_t f = begin; f < end; ++f) {
      if (offset[f] == offset[f + 1]) continue;
      q.has_points[f] = 1;
      const Face& c = t.triangles[f];
      std::array<double, 6> a{};
      std::array<Vec3, 3> g{};
      double e = 0;
      for (uint32_t k = offset[f]; k < offset[f + 1]; ++k) {
        const uint32_t i = point_of[k];
        const double w0 = proj.weight(i, 0), w1 = proj.weight(i, 1), w2 = proj.weight(i, 2);
        const Vec3 r = x0[c[0]] * w0 + x0[c[1]] * w1 + x0[c[2]] * w2 - points[i];
        e += length2(r);
        g[0] += r * w0;
        g[1] += r * w1;
        g[2] += r * w2;
        a[0] += w0 * w0;
        a[1] += w1 * w1;
        a[2] += w2 * w2;
        a[3] += w0 * w1;
        a[4] += w1 * w2;
        a[5] += w2 * w0;
      }
      q.a[f] = a;
      q.g[f] = g;
      sum += e;
    }
    q.e_partial[begin / kTriangleChunk] = sum;
  });
  const Incidence& inc = t.corner_vars;
  q.diagonal.assign(x0.size(), 0.0);
  parallelChunks(std::min(x0.size(), inc.offset.size() - 1), 4096, [&](size_t begin, size_t end) {
    for (size_t j = begin; j < end; ++j)
      for (uint32_t e = inc.offset[j]; e < inc.offset[j + 1]; ++e)
        q.diagonal[j] += 2 * q.a[inc.entry[e] / 3][inc.entry[e] % 3];
  });
  return q;
}

// The frozen energy: Σ |Σ_k w_k x_k − p_i|² + rho·Σ |x_j − anchor_j|² + mu·Σ θ^p + the orientation terms on a
// fixed triangulation and fixed projections.
struct Frozen {
  const Triangulation& tri;
  const Projections& proj;
  const FitQuadratic& quad;
  const std::vector<uint8_t>& fixed;
  int p;
  double mu, rho;
  Orientation orientation;
  mutable HingeScratch hinges;  // scratch of evaluate()

  // Triangle f's displacement δ_k = x_k − x0_k at corner k and the product (a_t δ)_k of FitQuadratic.
  Vec3 delta(const std::vector<Vec3>& x, uint32_t v) const { return x[v] - (*quad.x0)[v]; }
  static Vec3 rowTimes(const std::array<double, 6>& a, int k, Vec3 d0, Vec3 d1, Vec3 d2) {
    return k == 0   ? d0 * a[0] + d1 * a[3] + d2 * a[5]
           : k == 1 ? d0 * a[3] + d1 * a[1] + d2 * a[4]
                    : d0 * a[5] + d1 * a[4] + d2 * a[2];
  }

  // The fit term (FitQuadratic) plus the reverse term; with `gradient`, their gradient is written to it.
  double fit(const std::vector<Vec3>& x, std::vector<Vec3>* gradient) const {
    const size_t nt = tri.triangles.size();
    std::vector<double> partial(quad.e_partial.size(), 0.0);
    parallelChunks(nt, kTriangleChunk, [&](size_t begin, size_t end) {
      double s = quad.e_partial[begin / kTriangleChunk];
      for (size_t f = begin; f < end; ++f) {
        if (!quad.has_points[f]) continue;
        const Face& c = tri.triangles[f];
        const std::array<double, 6>& a = quad.a[f];
        const std::array<Vec3, 3>& g = quad.g[f];
        const Vec3 d0 = delta(x, c[0]), d1 = delta(x, c[1]), d2 = delta(x, c[2]);
        s += dot(g[0] * 2 + rowTimes(a, 0, d0, d1, d2), d0) + dot(g[1] * 2 + rowTimes(a, 1, d0, d1, d2), d1) +
             dot(g[2] * 2 + rowTimes(a, 2, d0, d1, d2), d2);
      }
      partial[begin / kTriangleChunk] = s;
    });
    double s = 0;
    for (double v : partial) s += v;
    double r = 0;
    for (size_t j = 0; j < x.size(); ++j) r += length2(x[j] - proj.anchor[j]);
    if (gradient) {
      // Per variable, 2 (g_tk + (a_t δ)_k) over its corners in incidence order, each computed where it is added.
      const Incidence& inc = tri.corner_vars;
      parallelChunks(x.size(), 4096, [&](size_t begin, size_t end) {
        for (size_t j = begin; j < end; ++j) {
          Vec3 gj;
          if (j + 1 < inc.offset.size())
            for (uint32_t e = inc.offset[j]; e < inc.offset[j + 1]; ++e) {
              const uint32_t f = inc.entry[e] / 3, k = inc.entry[e] % 3;
              if (!quad.has_points[f]) continue;
              const Face& c = tri.triangles[f];
              const Vec3 h = rowTimes(quad.a[f], int(k), delta(x, c[0]), delta(x, c[1]), delta(x, c[2]));
              gj += (quad.g[f][k] + h) * 2;
            }
          (*gradient)[j] = gj + (x[j] - proj.anchor[j]) * (2 * rho);
        }
      });
    }
    return s + rho * r;
  }

  double energy(const std::vector<Vec3>& x) const {
    return fit(x, nullptr) + mu * smoothness(tri, x, p, 1, nullptr, nullptr) +
           orientation.evaluate(x, nullptr, nullptr);
  }

  // Energy, gradient (zero on fixed variables) and the Gauss–Newton diagonal (for the preconditioner).
  double evaluate(const std::vector<Vec3>& x, std::vector<Vec3>& gradient, std::vector<double>& diagonal) const {
    gradient.resize(x.size());
    double e = fit(x, &gradient);
    diagonal.resize(x.size());
    for (size_t j = 0; j < x.size(); ++j) diagonal[j] = quad.diagonal[j] + 2 * rho;
    e += mu * smoothness(tri, x, p, mu, &gradient, &diagonal, &hinges);
    e += orientation.evaluate(x, &gradient, &diagonal);
    for (size_t j = 0; j < x.size(); ++j)
      if (fixed[j]) gradient[j] = Vec3{};
    return e;
  }
};

double dotFree(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double s = 0;
  for (size_t j = 0; j < a.size(); ++j) s += dot(a[j], b[j]);
  return s;
}

// A step along d from x (minimizeFrozen's line search); x_try holds the point it ends at.
struct LineStep {
  bool accepted = false;
  bool with_gradient = false;  // g_star and diag_star hold the gradient and Gauss–Newton diagonal at x_try
  double alpha = 0, energy = 0;
};

// The minimizer of the parabola through E(0), E'(0) and E(α0), α0 the previous step, kept when it beats α0;
// then Armijo backtracking by halving. The parabola's minimizer is usually the step taken: it is evaluated with
// its gradient (evaluate's energy is energy()'s to the bit), which is then the next iteration's.
LineStep lineSearch(const Frozen& f, const std::vector<Vec3>& x, const std::vector<Vec3>& d, double e, double slope,
                    double alpha0, std::vector<Vec3>& x_try, std::vector<Vec3>& x_star, std::vector<Vec3>& g_star,
                    std::vector<double>& diag_star) {
  auto along = [&](double a, std::vector<Vec3>& out) {
    parallelChunks(x.size(), 4096, [&](size_t begin, size_t end) {
      for (size_t j = begin; j < end; ++j) out[j] = x[j] + d[j] * a;
    });
  };
  LineStep s;
  s.alpha = alpha0;
  along(s.alpha, x_try);
  s.energy = f.energy(x_try);
  const double curvature = s.energy - e - slope * s.alpha;
  if (curvature > 0) {
    const double a_star = std::clamp(-slope * s.alpha * s.alpha / (2 * curvature), 0.1 * s.alpha, 10 * s.alpha);
    along(a_star, x_star);
    const double e_star = f.evaluate(x_star, g_star, diag_star);
    if (e_star < s.energy) {
      s.alpha = a_star;
      s.energy = e_star;
      x_try.swap(x_star);
      s.with_gradient = true;
    }
  }
  for (int k = 0; k < kLineSearchHalvings; ++k) {
    if (s.energy <= e + kArmijo * s.alpha * slope) {
      s.accepted = true;
      return s;
    }
    s.alpha *= 0.5;
    along(s.alpha, x_try);
    s.energy = f.energy(x_try);
    s.with_gradient = false;
  }
  return s;
}

// Preconditioned nonlinear CG (Polak–Ribière+) on the frozen energy; returns the final frozen energy.
double minimizeFrozen(const Frozen& f, std::vector<Vec3>& x, int iterations) {
  size_t n = x.size();
  std::vector<Vec3> g, z(n), d(n), x_try(n), x_star(n), g_star;
  std::vector<double> diag, diag_star;
  double e = f.evaluate(x, g, diag);
  // A floor on the preconditioner for variables no point projects to (relative to the mean diagonal).
  double mean_diag = 0;
  for (double v : diag) mean_diag += v;
  mean_diag = std::max(mean_diag / double(std::max<size_t>(n, 1)), std::numeric_limits<double>::min());
  auto precondition = [&](const std::vector<Vec3>& grad, const std::vector<double>& dg, std::vector<Vec3>& out) {
    for (size_t j = 0; j < n; ++j) out[j] = grad[j] / (dg[j] + 1e-3 * mean_diag);
  };
  precondition(g, diag, z);
  for (size_t j = 0; j < n; ++j) d[j] = -z[j];
  double gz = dotFree(g, z);
  double step = 1;
  for (int it = 0; it < iterations; ++it) {
    double slope = dotFree(g, d);
    if (!(slope < 0)) {
      for (size_t j = 0; j < n; ++j) d[j] = -z[j];
      slope = -gz;
      if (!(slope < 0)) break;
    }
    const LineStep ls = lineSearch(f, x, d, e, slope, step, x_try, x_star, g_star, diag_star);
    step = ls.alpha;
    if (!ls.accepted) break;
    x.swap(x_try);
    double e_prev = e;
    std::vector<Vec3> g_new;
    if (ls.with_gradient) {
      e = ls.energy;
      g_new.swap(g_star);
      diag.swap(diag_star);
    } else {
      e = f.evaluate(x, g_new, diag);
    }
    std::vector<Vec3> z_new(n);
    precondition(g_new, diag, z_new);
    double gz_new = dotFree(g_new, z_new);
    double beta = std::max(0.0, (gz_new - dotFree(g, z_new)) / gz);
    for (size_t j = 0; j < n; ++j) d[j] = d[j] * beta - z_new[j];
    g.swap(g_new);
    z.swap(z_new);
    gz = gz_new;
    if (e_prev - e < kInnerTolerance * e_prev) break;
  }
  return e;
}

// Fold repair (§4.6: the smoothness term is there "to keep the mesh from folding over"; it cannot undo a
// fold that sampling and zippering made, since unfolding a triangle means lifting it off the surface the fit
// holds it to). A triangle is folded when its normal opposes the reference's normal at the closest point of
// its centroid; each free variable of a folded triangle moves to the reference point closest to the mean of
// its neighbours in the triangulation. Returns the folded triangles found. `hints` (per triangle) seeds each
// centroid's closest-point query and receives its face.
size_t repairFolds(const Triangulation& t, const Mesh& reference, const Bvh& reference_bvh,
                   const std::vector<uint8_t>& fixed, std::vector<Vec3>& x, std::vector<uint32_t>& hints) {
  const size_t nt = t.triangles.size();
  std::vector<uint8_t> folded(nt, 0);
  hints.resize(nt, kNone);
  parallelChunks(nt, kChunk, [&](size_t begin, size_t end) {
    std::vector<Vec3> centroid(end - begin);
    for (size_t i = begin; i < end; ++i) {
      const Face& f = t.triangles[i];
      centroid[i - begin] = (x[f[0]] + x[f[1]] + x[f[2]]) / 3.0;
    }
    std::vector<ClosestPoint> cps(end - begin);
    closestPointsHinted(reference_bvh, centroid.data(), hints.data() + begin, end - begin, cps.data());
    for (size_t i = begin; i < end; ++i) {
      const Face& f = t.triangles[i];
      Vec3 nf = cross(x[f[1]] - x[f[0]], x[f[2]] - x[f[0]]);
      const ClosestPoint& cp = cps[i - begin];
      hints[i] = cp.face;
      if (!(length2(nf) > 0)) continue;
      const Face& g = reference.faces[cp.face];
      const Vec3& a = reference.positions[g[0]];
      Vec3 nr = cross(reference.positions[g[1]] - a, reference.positions[g[2]] - a);
      folded[i] = dot(nf, nr) < 0;
    }
  });
  std::vector<uint8_t> moving(x.size(), 0);
  size_t count = 0;
  for (size_t i = 0; i < nt; ++i)
    if (folded[i]) {
      ++count;
      for (uint32_t v : t.triangles[i])
        if (!fixed[v]) moving[v] = 1;
    }
  if (count == 0) return 0;
  std::vector<Vec3> sum(x.size(), Vec3{});
  std::vector<uint32_t> degree(x.size(), 0);
  for (const Face& f : t.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t v = f[size_t(k)];
      if (!moving[v]) continue;
      // Each neighbour counted once per triangle side it shares: its two edges in the fan weigh it alike.
      sum[v] += x[f[size_t((k + 1) % 3)]] + x[f[size_t((k + 2) % 3)]];
      degree[v] += 2;
    }
  std::vector<Vec3> target = x;
  for (size_t v = 0; v < x.size(); ++v)
    if (moving[v] && degree[v] > 0) target[v] = closestPoint(reference_bvh, sum[v] / double(degree[v])).point;
  x.swap(target);
  return count;
}

// Float positions as the MCGIM stores them, hashed: the watertightness test welds samples by exact position.
struct PositionKey {
  float x, y, z;
  explicit PositionKey(const Vec3& v) : x(float(v.x)), y(float(v.y)), z(float(v.z)) {}
  bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash {
  size_t operator()(const PositionKey& k) const {
    uint32_t b[3];
    std::memcpy(b, &k, sizeof b);
    return size_t(b[0]) * 0x9E3779B97F4A7C15ull ^ size_t(b[1]) * 0xC2B2AE3D27D4EB4Full ^ size_t(b[2]);
  }
};

// Whether no two of the positions are equal as floats (the weld of measureWatertightness is then the identity).
bool allApart(const std::vector<Vec3>& x) {
  std::vector<std::array<uint32_t, 3>> keys(x.size());
  parallelChunks(x.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t j = begin; j < end; ++j) {
      // + 0.0f makes −0 and +0 one key; a NaN's key equals only its own bits, so it never hides a coincidence.
      const float c[3] = {float(x[j].x) + 0.0f, float(x[j].y) + 0.0f, float(x[j].z) + 0.0f};
      std::memcpy(keys[j].data(), c, sizeof c);
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  return std::adjacent_find(keys.begin(), keys.end()) == keys.end();
}

// Variables that were apart in `before` and coincide in `after` would be welded into one vertex and pinch
// the surface: each such variable, after the first in index order, goes back to its `before` position, until
// no new coincidence is left (or all of `after` goes back). Coincidences already in `before` are kept.
// Returns whether `after` came with no two positions equal (allApart; nothing to do then).
bool keepVariablesApart(const std::vector<Vec3>& before, std::vector<Vec3>& after) {
  if (allApart(after)) return true;
  for (int pass = 0; pass < 4; ++pass) {
    std::unordered_map<PositionKey, uint32_t, PositionHash> first;
    first.reserve(after.size());
    bool changed = false;
    for (uint32_t j = 0; j < after.size(); ++j) {
      auto [it, inserted] = first.emplace(PositionKey(after[j]), j);
      if (inserted || before[it->second] == before[j]) continue;
      if (!(after[j] == before[j])) {
        after[j] = before[j];
        changed = true;
      } else if (!(after[it->second] == before[it->second])) {
        after[it->second] = before[it->second];
        it->second = j;
        changed = true;
      }
    }
    if (!changed) return false;
  }
  after = before;
  return false;
}

// The variables on edges with more than two faces in the welded reconstruction of positions `x` (samples
// welded by position, degenerate and duplicate triangles dropped, as measureWatertightness does). Moving
// samples re-chooses diagonals (§3), and at a zippered seam a new diagonal can duplicate an edge the other
// chart already has.
// When no two variables share a position (`apart`: known so, else checked), it is the triangulation's list, and
// `triangulation` (if given) receives that triangulation.
std::vector<uint32_t> nonManifoldVariables(const GeometryImage& image, const std::vector<uint32_t>& sample_var,
                                           const std::vector<Vec3>& x,
                                           std::optional<Triangulation>* triangulation = nullptr, bool apart = false) {
  if (apart || allApart(x)) {
    Triangulation t = triangulate(image, sample_var);
    std::vector<uint32_t> out = t.nonmanifold;
    if (triangulation) *triangulation = std::move(t);
    return out;
  }
  std::unordered_map<PositionKey, uint32_t, PositionHash> weld;
  weld.reserve(x.size());
  std::vector<uint32_t> welded(x.size());
  for (uint32_t j = 0; j < x.size(); ++j) welded[j] = weld.emplace(PositionKey(x[j]), j).first->second;
  std::vector<Face> faces;
  faces.reserve(2 * x.size());
  for (int y = 0; y + 1 < image.height; ++y)
    for (int xx = 0; xx + 1 < image.width; ++xx) {
      std::array<Face, 2> quad;
      int n = quadTriangles(image, xx, y, quad);
      for (int k = 0; k < n; ++k) {
        Face f{welded[sample_var[quad[size_t(k)][0]]], welded[sample_var[quad[size_t(k)][1]]],
               welded[sample_var[quad[size_t(k)][2]]]};
        if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
        std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());  // canonical, orientation kept
        faces.push_back(f);
      }
    }
  // Equal faces are interchangeable and (lo, hi, face) is unique: the parallel sorts give one order.
  tbb::parallel_sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  std::vector<std::array<uint32_t, 3>> edges;  // lo, hi, face
  edges.reserve(3 * faces.size());
  for (uint32_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = faces[i][size_t(k)], b = faces[i][size_t((k + 1) % 3)];
      edges.push_back({std::min(a, b), std::max(a, b), i});
    }
  tbb::parallel_sort(edges.begin(), edges.end());
  std::vector<uint8_t> bad_welded(x.size(), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j][0] == edges[i][0] && edges[j][1] == edges[i][1]) ++j;
    if (j - i > 2)
      for (size_t e = i; e < j; ++e)
        for (uint32_t v : faces[edges[e][2]]) bad_welded[v] = 1;
    i = j;
  }
  std::vector<uint32_t> out;
  for (uint32_t j = 0; j < x.size(); ++j)
    if (bad_welded[welded[j]]) out.push_back(j);
  return out;
}

// The zipper survives optimization (§4.5): variables around edges that became non-manifold go back
// to `before` (with everything welded to them) until no more edges are non-manifold than in `before`, or all
// of `after` goes back. Each try is written into `image` (whose diagonals the check follows), and so is the result.
// Returns the triangulation of the result when the check computed it (nonManifoldVariables). `apart`: no two
// positions of `after` are equal (allApart), known before the first pass.
std::optional<Triangulation> keepManifold(GeometryImage& image, const std::vector<uint32_t>& sample_var,
                                          const std::vector<Vec3>& before, size_t before_bad, std::vector<Vec3>& after,
                                          bool apart) {
  for (int pass = 0; pass < 8; ++pass) {
    writeBack(sample_var, after, image);
    std::optional<Triangulation> t;
    std::vector<uint32_t> bad = nonManifoldVariables(image, sample_var, after, &t, apart && pass == 0);
    if (bad.size() <= before_bad) return t;
    bool changed = false;
    for (uint32_t j : bad)
      if (!(after[j] == before[j])) {
        after[j] = before[j];
        changed = true;
      }
    if (!changed) break;
  }
  after = before;
  writeBack(sample_var, after, image);
  return std::nullopt;
}

}  // namespace

double dihedralAngle(Vec3 a, Vec3 b, Vec3 c, Vec3 d, std::array<Vec3, 4>* gradient) {
  Vec3 e = b - a;
  Vec3 n1 = cross(c - a, c - b), n2 = cross(d - b, d - a);
  double le = length(e);
  double theta = le > 0 ? std::atan2(dot(cross(n1, n2), e) / le, dot(n1, n2)) : 0.0;
  if (gradient) {
    double l1 = length2(n1), l2 = length2(n2), e4 = le * le * le * le;
    if (!(le > 0) || !(l1 > kDegenerateHinge * e4) || !(l2 > kDegenerateHinge * e4)) {
      *gradient = {};
      return theta;
    }
    Vec3 u1 = n1 / l1, u2 = n2 / l2;
    Vec3 ue = e / le;
    (*gradient)[2] = -(u1 * le);
    (*gradient)[3] = -(u2 * le);
    (*gradient)[0] = -(u1 * dot(c - b, ue) + u2 * dot(d - b, ue));
    (*gradient)[1] = u1 * dot(c - a, ue) + u2 * dot(d - a, ue);
  }
  return theta;
}

namespace {

// The 4-neighbour steps of the grid.
constexpr std::array<std::array<int, 2>, 4> kSteps{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};

// Free variables with a sample fewer than `band` 4-neighbour steps from its chart's boundary (a sample with a
// 4-neighbour outside the grid, undefined or of another chart).
std::vector<uint8_t> boundaryBand(const GeometryImage& image, const std::vector<uint32_t>& sample_var,
                                  const std::vector<uint8_t>& fixed, int band) {
  const int w = image.width, h = image.height;
  std::vector<int> dist(image.size(), std::numeric_limits<int>::max());
  std::vector<size_t> queue;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = image.index(x, y);
      if (!image.defined(i)) continue;
      for (auto [dx, dy] : kSteps)
        if (!image.defined(x + dx, y + dy) || image.chart[image.index(x + dx, y + dy)] != image.chart[i]) {
          dist[i] = 0;
          queue.push_back(i);
          break;
        }
    }
  for (size_t q = 0; q < queue.size(); ++q) {
    const size_t i = queue[q];
    const int x = int(i % size_t(w)), y = int(i / size_t(w));
    if (dist[i] + 1 >= band) continue;
    for (auto [dx, dy] : kSteps) {
      if (!image.defined(x + dx, y + dy)) continue;
      const size_t k = image.index(x + dx, y + dy);
      if (image.chart[k] == image.chart[i] && dist[k] > dist[i] + 1) {
        dist[k] = dist[i] + 1;
        queue.push_back(k);
      }
    }
  }
  std::vector<uint8_t> moving(fixed.size(), 0);
  for (size_t s = 0; s < image.size(); ++s)
    if (sample_var[s] != kNone && dist[s] < band && !fixed[sample_var[s]]) moving[sample_var[s]] = 1;
  return moving;
}

Vec3 closestOnSegment(Vec3 a, Vec3 b, Vec3 p) {
  const Vec3 e = b - a;
  const double len2 = length2(e);
  return a + e * (len2 > 0 ? std::clamp(dot(p - a, e) / len2, 0.0, 1.0) : 0.0);
}

// OptimizeOptions::regularize_iterations Jacobi steps on the variables `moving` (see optimize.h). A sample
// votes for the mean of its in-chart 4-neighbours of other variables when it has at least two; a variable
// moves towards the mean of its samples' votes (along its seam when it joins two charts), then onto the
// reference. Returns the variables moved.
size_t regularize(const GeometryImage& image, const std::vector<uint32_t>& sample_var,
                  const std::vector<uint8_t>& moving, const Bvh& reference_bvh, const OptimizeOptions& options,
                  std::vector<Vec3>& x) {
  const size_t n = x.size();
  std::vector<uint8_t> moved(n, 0);
  // Seam variables (samples in two or more charts) and their seam neighbours (4-neighbours of their samples
  // that are seam variables too): along a cut-path, the previous and the next.
  std::vector<std::vector<uint32_t>> charts_of(n), seam_neighbours(n);
  auto addOnce = [](std::vector<uint32_t>& list, uint32_t value) {
    if (std::find(list.begin(), list.end(), value) == list.end()) list.push_back(value);
  };
  for (size_t s = 0; s < image.size(); ++s)
    if (sample_var[s] != kNone) addOnce(charts_of[sample_var[s]], image.chart[s]);
  for (int y = 0; y < image.height; ++y)
    for (int xx = 0; xx < image.width; ++xx) {
      const uint32_t v = sample_var[image.index(xx, y)];
      if (v == kNone || charts_of[v].size() < 2) continue;
      for (auto [dx, dy] : kSteps) {
        if (!image.defined(xx + dx, y + dy)) continue;
        const uint32_t k = sample_var[image.index(xx + dx, y + dy)];
        if (k != v && charts_of[k].size() >= 2) addOnce(seam_neighbours[v], k);
      }
    }
  for (int it = 0; it < options.regularize_iterations; ++it) {
    std::vector<Vec3> vote(n, Vec3{});
    std::vector<double> votes(n, 0);
    for (int y = 0; y < image.height; ++y)
      for (int xx = 0; xx < image.width; ++xx) {
        const size_t i = image.index(xx, y);
        const uint32_t v = sample_var[i];
        if (v == kNone || !moving[v]) continue;
        Vec3 sum{};
        double count = 0;
        for (auto [dx, dy] : kSteps) {
          if (!image.defined(xx + dx, y + dy)) continue;
          const size_t k = image.index(xx + dx, y + dy);
          if (image.chart[k] != image.chart[i] || sample_var[k] == v) continue;
          sum += x[sample_var[k]];
          count += 1;
        }
        if (count < 2) continue;
        vote[v] += sum / count;
        votes[v] += 1;
      }
    std::vector<uint32_t> vars;
    std::vector<Vec3> targets;
    for (size_t j = 0; j < n; ++j)
      if (votes[j] > 0) {
        vars.push_back(uint32_t(j));
        Vec3 t = x[j] + (vote[j] / votes[j] - x[j]) * options.regularize_step;
        // A seam variable between two charts slides along its seam (the polyline through its seam neighbours),
        // which zippering put on the cut-path, so creases along cut-paths stay sharp.
        if (charts_of[j].size() == 2 && seam_neighbours[j].size() == 2) {
          const Vec3 a = x[seam_neighbours[j][0]], m = x[j], b = x[seam_neighbours[j][1]];
          const Vec3 on_a = closestOnSegment(a, m, t), on_b = closestOnSegment(m, b, t);
          t = length2(t - on_a) <= length2(t - on_b) ? on_a : on_b;
        }
        targets.push_back(t);
      }
    const std::vector<ClosestPoint> cps = closestPoints(reference_bvh, targets);
    for (size_t k = 0; k < vars.size(); ++k) {
      x[vars[k]] = cps[k].point;
      moved[vars[k]] = 1;
    }
  }
  return size_t(std::count(moved.begin(), moved.end(), uint8_t(1)));
}

// One variable per cluster (ZipperedImage::cluster; one per sample without it): the variable of each sample and
// the representative sample (the cluster's smallest sample index) of each variable, in sample order.
struct Variables {
  std::vector<uint32_t> sample_var;  // per sample: its variable, kNone where undefined
  std::vector<uint32_t> var_sample;  // per variable: its representative sample
  std::vector<uint8_t> fixed;        // per variable: a cluster with an on_mesh_boundary sample, held fixed
};

// The variables of `input`'s clusters.
Variables clusterVariables(const ZipperedImage& input) {
  const GeometryImage& image = input.image;
  const size_t samples = image.size();
  Variables v;
  bool have_clusters = input.cluster.size() == samples;
  v.sample_var.assign(samples, kNone);
  for (size_t s = 0; s < samples; ++s) {
    if (!image.defined(s)) continue;
    uint32_t rep_sample = have_clusters ? input.cluster[s] : uint32_t(s);
    if (rep_sample >= samples || !image.defined(rep_sample)) rep_sample = uint32_t(s);
    if (v.sample_var[rep_sample] == kNone) {
      v.sample_var[rep_sample] = uint32_t(v.var_sample.size());
      v.var_sample.push_back(rep_sample);
    }
    v.sample_var[s] = v.sample_var[rep_sample];
  }
  v.fixed.assign(v.var_sample.size(), 0);
  if (input.on_mesh_boundary.size() == samples)
    for (size_t s = 0; s < samples; ++s)
      if (v.sample_var[s] != kNone && input.on_mesh_boundary[s]) v.fixed[v.sample_var[s]] = 1;
  return v;
}

// Per variable: its representative sample's position in `image`.
std::vector<Vec3> variablePositions(const GeometryImage& image, const Variables& vars) {
  std::vector<Vec3> x(vars.var_sample.size());
  for (size_t j = 0; j < x.size(); ++j) x[j] = toVec(image.position[vars.var_sample[j]]);
  return x;
}

// Dense reference points (§4.6, Hoppe et al.): the reference vertices used by faces, then area-uniform random
// points, at least points_per_sample per defined sample in all; in Morton order, which every projection queries
// them in (neighbours in space, neighbours in the BVHs).
std::vector<Vec3> referencePoints(const Mesh& reference, const AreaTable& table, size_t defined,
                                  const OptimizeOptions& options) {
  std::vector<Vec3> points;
  std::vector<uint8_t> used(reference.positions.size(), 0);
  for (const Face& f : reference.faces)
    for (uint32_t v : f) used[v] = 1;
  for (size_t v = 0; v < reference.positions.size(); ++v)
    if (used[v]) points.push_back(reference.positions[v]);
  size_t wanted = size_t(std::ceil(std::max(10.0, options.points_per_sample) * double(defined)));
  std::vector<SurfacePoint> random = sampleSurface(reference, table, wanted, mixSeed(options.seed, 0x6f7074));
  const size_t first = points.size();
  points.resize(first + random.size());
  parallelChunks(random.size(), kChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) points[first + i] = surfacePosition(reference, random[i]);
  });
  std::vector<Vec3> sorted(points.size());
  const std::vector<uint32_t> order = mortonOrder(points);
  parallelChunks(order.size(), kChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) sorted[i] = points[order[i]];
  });
  return sorted;
}

// Trial positions x_try made storable: rounded to float, with no new coincidence of variables apart in x
// (keepVariablesApart) and no more non-manifold edges than nonmanifold_before (keepManifold); written into
// `image`. Returns their triangulation.
Triangulation settleTrial(GeometryImage& image, const std::vector<uint32_t>& sample_var, const std::vector<Vec3>& x,
                          size_t nonmanifold_before, std::vector<Vec3>& x_try) {
  roundToFloat(x_try);
  const bool apart = keepVariablesApart(x, x_try);
  writeBack(sample_var, x_try, image);
  std::optional<Triangulation> t = keepManifold(image, sample_var, x, nonmanifold_before, x_try, apart);
  return t ? std::move(*t) : triangulate(image, sample_var);
}

// §4.6 boundary regularization (regularize) of the positions x, settled (settleTrial). Returns the variables
// the regularization moved.
size_t regularizeBoundaries(GeometryImage& image, const Variables& vars, const Bvh& reference_bvh,
                            const OptimizeOptions& options, size_t nonmanifold_before, std::vector<Vec3>& x) {
  std::vector<Vec3> x_reg = x;
  const size_t moved =
      regularize(image, vars.sample_var, boundaryBand(image, vars.sample_var, vars.fixed, options.regularize_band),
                 reference_bvh, options, x_reg);
  settleTrial(image, vars.sample_var, x, nonmanifold_before, x_reg);
  x.swap(x_reg);
  return moved;
}

// The orientation term's stencils (§3 normals): one per defined sample, in grid order, except those whose
// difference is one variable minus itself (a zero normal wherever it moves) or whose reference normal at the
// closest point of x is zero. Rows in parallel, concatenated in order.
std::vector<NormalStencil> normalStencils(const GeometryImage& image, const std::vector<uint32_t>& sample_var,
                                          const std::vector<Vec3>& x, const Mesh& reference, const Bvh& reference_bvh,
                                          const std::vector<Vec3>& reference_normals) {
  std::vector<std::vector<NormalStencil>> rows(size_t(std::max(0, image.height)));
  parallelFor(rows.size(), [&](size_t row) {
    const int yy = int(row);
    for (int xx = 0; xx < image.width; ++xx) {
      const size_t sidx = image.index(xx, yy);
      if (sample_var[sidx] == kNone) continue;
      const uint32_t v = sample_var[sidx];
      auto at = [&](int ax, int ay) { return image.defined(ax, ay) ? sample_var[image.index(ax, ay)] : v; };
      NormalStencil st{v, at(xx + 1, yy), at(xx - 1, yy), at(xx, yy + 1), at(xx, yy - 1), {}};
      if (st.r == st.l || st.u == st.d) continue;
      const ClosestPoint cp = closestPoint(reference_bvh, x[v]);
      st.n = interpolateNormal(reference_normals, reference.faces[cp.face], cp.u, cp.v);
      const Face& rf = reference.faces[cp.face];
      const Vec3 fn = normalize(cross(reference.positions[rf[1]] - reference.positions[rf[0]],
                                      reference.positions[rf[2]] - reference.positions[rf[0]]));
      st.smooth = true;
      for (uint32_t corner : rf) st.smooth = st.smooth && dot(fn, reference_normals[corner]) >= kAlignmentCos;
      if (length2(st.n) > 0) rows[row].push_back(st);
    }
  });
  std::vector<NormalStencil> stencils;
  for (const std::vector<NormalStencil>& r : rows) stencils.insert(stencils.end(), r.begin(), r.end());
  return stencils;
}

// The weights of the true energy (optimize.h): the dihedral angles' norm p, mu, rho and the orientation term.
struct EnergyWeights {
  int p = 2;
  double mu = 0, rho = 0;
  Orientation orientation;
};

// The weights for the triangulation `tri` of x, `points` reference points and `defined` samples.
EnergyWeights energyWeights(const OptimizeOptions& options, const Triangulation& tri, const std::vector<Vec3>& x,
                            size_t points, size_t defined, const std::vector<NormalStencil>& stencils,
                            const Incidence& stencil_vars) {
  EnergyWeights w;
  w.rho = std::max(0.0, options.reverse_weight);
  // μ makes the smoothness term scale-free: `smoothness` × (mean squared hinge edge length) × (points per
  // hinge), so the two terms compare per edge as (fit error / edge length)² against smoothness·θ^p.
  double mean_edge2 = 0;
  for (const Hinge& h : tri.hinges) mean_edge2 += length2(x[h.b] - x[h.a]);
  mean_edge2 /= double(std::max<size_t>(tri.hinges.size(), 1));
  w.p = std::max(2, options.p);
  w.mu = options.smoothness * mean_edge2 * double(points) / double(std::max<size_t>(tri.hinges.size(), 1));
  // Orientation term: kappa = orientation_weight·A·(points per sample), so a fully flipped stencil costs about
  // as much as that sample's share of reference points one hinge length off.
  if ((options.orientation_weight > 0 || options.alignment_weight > 0) && mean_edge2 > 0) {
    const double per_sample = mean_edge2 * double(points) / double(std::max<size_t>(defined, 1));
    w.orientation.stencils = &stencils;
    w.orientation.stencil_vars = &stencil_vars;
    w.orientation.inv_area = 1 / mean_edge2;
    w.orientation.tau = options.orientation_margin;
    w.orientation.kappa = std::max(0.0, options.orientation_weight) * per_sample;
    w.orientation.kappa_align = std::max(0.0, options.alignment_weight) * per_sample;
  }
  return w;
}

// The true energy and the terms the report holds: fit (points and reverse term), smoothness, and orientation
// (with alignment).
struct EnergyTerms {
  double total = 0, fit = 0, smooth = 0, orient = 0;
};

// The true energy of positions xs on the triangulation t with the projections pr.
EnergyTerms trueEnergy(const EnergyWeights& w, const Triangulation& t, const Projections& pr,
                       const std::vector<Vec3>& xs) {
  double s = smoothness(t, xs, w.p, 1, nullptr, nullptr);
  double o = w.orientation.evaluate(xs, nullptr, nullptr);
  EnergyTerms e;
  e.fit = pr.distance2 + w.rho * pr.anchor_distance2;
  e.smooth = w.mu * s;
  e.orient = o;
  e.total = pr.distance2 + w.rho * pr.anchor_distance2 + w.mu * s + o;
  return e;
}

// Appends e to the report's energies and terms.
void recordEnergy(OptimizeReport& rep, const EnergyTerms& e) {
  rep.energy.push_back(e.total);
  rep.fit.push_back(e.fit);
  rep.smoothness.push_back(e.smooth);
  rep.orientation.push_back(e.orient);
}

// The current positions with their triangulation, projections and energy.
struct Iterate {
  std::vector<Vec3> x;
  Triangulation tri;
  Projections proj;                 // its faces: the next projection's hints
  std::vector<uint32_t> fold_hint;  // per triangle: the reference face closest to its centroid when last repaired
  EnergyTerms energy;
};

// What every outer iteration uses: the image (its diagonals follow the positions), the variables, the
// reference, its points, the energy's weights.
struct Refit {
  GeometryImage& image;
  const Variables& vars;
  const Mesh& reference;
  const Bvh& reference_bvh;
  const std::vector<Vec3>& points;
  const EnergyWeights& weights;
  size_t nonmanifold_before;
  Bvh& approx_bvh;  // one tree for every projection, refit as the samples move
};

// The step from it.x 2^-back of the way to x_new, settled (settleTrial), with its diagonals re-chosen (§3) and
// its points re-projected: it replaces `it` when its true energy is no higher. Returns whether it did.
bool tryStep(Refit& f, const std::vector<Vec3>& x_new, int back, Iterate& it) {
  const size_t n = it.x.size();
  std::vector<Vec3> x_try(n);
  double t = std::ldexp(1.0, -back);
  for (size_t j = 0; j < n; ++j) x_try[j] = it.x[j] + (x_new[j] - it.x[j]) * t;
  Triangulation tri_try = settleTrial(f.image, f.vars.sample_var, it.x, f.nonmanifold_before, x_try);
  // Triangle i stays the same quad's triangle as diagonals flip: the last faces are good hints.
  Projections proj_try = project(tri_try, x_try, f.points, it.proj.face, f.approx_bvh);
  anchorVariables(f.reference_bvh, x_try, it.proj.anchor_face, proj_try);
  const EnergyTerms e_try = trueEnergy(f.weights, tri_try, proj_try, x_try);
  if (!(e_try.total <= it.energy.total)) return false;
  it.x.swap(x_try);
  it.tri = std::move(tri_try);
  it.proj = std::move(proj_try);
  it.energy = e_try;
  return true;
}

// One outer iteration (Hoppe's alternation): fold repair (OptimizeOptions::repair_folds), the frozen energy
// minimized, fixed variables kept, then the step halved while the true energy rises (tryStep). Returns whether
// a step was accepted; else `it` is unchanged and the image holds its positions again.
bool outerIteration(Refit& f, const OptimizeOptions& options, Iterate& it) {
  const Variables& vars = f.vars;
  std::vector<Vec3> x_new = it.x;
  if (options.repair_folds) repairFolds(it.tri, f.reference, f.reference_bvh, vars.fixed, x_new, it.fold_hint);
  const EnergyWeights& w = f.weights;
  {  // the frozen energy and its scratch are freed before tryStep projects
    const FitQuadratic quad = fitQuadratic(it.tri, it.proj, f.points, it.x);
    Frozen frozen{it.tri, it.proj, quad, vars.fixed, w.p, w.mu, w.rho, w.orientation, {}};
    minimizeFrozen(frozen, x_new, options.inner_iterations);
  }
  for (size_t j = 0; j < x_new.size(); ++j)
    if (vars.fixed[j]) x_new[j] = it.x[j];
  bool accepted = false;
  for (int back = 0; back <= kOuterBacktracks && !accepted; ++back) accepted = tryStep(f, x_new, back, it);
  if (!accepted) writeBack(vars.sample_var, it.x, f.image);
  return accepted;
}

}  // namespace

ZipperedImage optimize(const Mesh& reference, const ZipperedImage& input, const OptimizeOptions& options,
                       OptimizeReport* report, Progress& progress) {
  OptimizeReport local;
  OptimizeReport& rep = report ? *report : local;
  rep = OptimizeReport{};
  ZipperedImage out = input;
  GeometryImage& image = out.image;
  if (image.position.size() != image.size() || image.chart.size() != image.size()) return out;

  const Variables vars = clusterVariables(input);
  Iterate it;
  it.x = variablePositions(image, vars);
  AreaTable table = areaTable(reference);
  if (it.x.empty() || !(table.area > 0)) return out;
  const size_t defined = countDefined(image);
  const std::vector<Vec3> points = referencePoints(reference, table, defined, options);
  rep.variables = it.x.size();
  rep.points = points.size();
  // Positions as the MCGIM stores them (float), so the energy measures what is written.
  roundToFloat(it.x);

  Bvh reference_bvh = buildBvh(reference.positions, reference.faces);
  // Samples on non-manifold welded edges of the input (none for a zippered MCGIM); never more afterwards.
  const size_t nonmanifold_before = nonManifoldVariables(image, vars.sample_var, it.x).size();
  if (options.regularize_iterations > 0 && options.regularize_band > 0 && options.regularize_step > 0)
    rep.regularized = regularizeBoundaries(image, vars, reference_bvh, options, nonmanifold_before, it.x);

  it.tri = triangulate(image, vars.sample_var);
  if (it.tri.triangles.empty()) return out;
  Bvh approx_bvh;  // built again only if the triangle count changes
  it.proj = project(it.tri, it.x, points, {}, approx_bvh);
  const std::vector<Vec3> reference_normals = vertexNormals(reference);
  anchorVariables(reference_bvh, it.x, {}, it.proj);
  const std::vector<NormalStencil> stencils =
      normalStencils(image, vars.sample_var, it.x, reference, reference_bvh, reference_normals);
  const Incidence stencil_vars = incidence<4>(stencils.size(), it.x.size(), [&](size_t i, uint32_t k) {
    const NormalStencil& t = stencils[i];
    return k == 0 ? t.r : k == 1 ? t.l : k == 2 ? t.u : t.d;
  });
  const EnergyWeights weights = energyWeights(options, it.tri, it.x, points.size(), defined, stencils, stencil_vars);
  it.energy = trueEnergy(weights, it.tri, it.proj, it.x);
  recordEnergy(rep, it.energy);

  Refit refit{image, vars, reference, reference_bvh, points, weights, nonmanifold_before, approx_bvh};
  progress.stage("optimize");
  for (int outer = 0; outer < options.outer_iterations; ++outer) {
    if (progress.cancelled()) break;
    progress.update(double(outer) / double(std::max(1, options.outer_iterations)));
    const bool accepted = outerIteration(refit, options, it);
    recordEnergy(rep, it.energy);
    if (!accepted) break;
  }
  writeBack(vars.sample_var, it.x, image);
  progress.update(1);
  return out;
}

}  // namespace mcgim
