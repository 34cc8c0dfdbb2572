// §4.2 Chart parametrization. The paper minimizes the L2 geometric stretch of Sander et al. 2001 with a free
// boundary by the hierarchical method of Sander et al. 2002; here the same objective is minimized by a
// projected Newton method (per-triangle Hessians made positive semi-definite from the analytic eigensystem
// of an isotropic energy, Smith, de Goes and Kim 2019), which reaches the optimum in a few tens of steps.
//
// Objective. L2 stretch is scale dependent (blowing the domain up lowers it), so the scale-free quantity
//   L2² = (Σ_T A_T (σ1⁻² + σ2⁻²)/2) · (Σ_T A_T σ1σ2) / (Σ_T A_T)²
// is minimized (σ: singular values of the surface→uv Jacobian, A_T: surface area). For E = Σ A (σ1⁻²+σ2⁻²)/2
// and U = Σ A σ1σ2 (the uv area), min over scale k of E/k² + U k² is 2·sqrt(E·U), so minimizing the
// per-triangle energy ψ = (σ1⁻² + σ2⁻²)/2 + σ1σ2 minimizes L2² up to scale, and at the optimum E = U, i.e. the
// uv area is L2 times the surface area.
//
// Injectivity. ψ is a barrier for σ2 → 0, and every step stays below the first t at which a triangle
// degenerates (a quadratic per triangle). The boundary gets a barrier too (vertex–edge distance and exterior
// corner angle, after Smith and Schaefer 2015) and a continuous contact check that caps the step before a
// boundary vertex reaches a boundary edge; the discrete checks (uniform grid over boundary edges, uv angle
// sums) run on every accepted step. A chart whose step was capped counts as repaired; one whose final map
// still fails the full check falls back to its bijective start (also a repair).
//
// Start. Free-boundary LSCM (Lévy et al. 2002) when it is injective, else (or when LSCM's stretch is high) the
// lesser-stretch of it and Tutte's embedding with mean-value weights (Floater 2003), boundary by arc length on
// an ellipse with LSCM's principal axes (a circle without LSCM): convex, so bijective by Floater's theorem.
//
// Relative scaling (Sander et al. 2002): with chart i of area A_i and stretch L_i scaled by s_i, the atlas
// L2² ∝ (Σ A_i L_i² / s_i²)(Σ A_i s_i²); it is least for s_i² ∝ L_i, giving efficiency (Σ A_i)² / (Σ A_i L_i)².
#include "parametrize.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <thread>
#include <tuple>

namespace mcgim {
namespace {

constexpr double kPi = std::numbers::pi;
// Boundary barrier reach ε as a fraction of the chart's mean boundary edge length, and its weight per pair as
// a multiple of the surface area per boundary edge (the stretch energy is about 2 per unit surface area).
constexpr double kBarrierReach = 1.0;
constexpr double kBarrierWeight = 1.0;
// Exterior angle (radians) below which a boundary vertex's corner barrier acts, keeping uv angle sums < 2π.
constexpr double kAngleReach = 0.1;
// An injective LSCM start with L2 stretch below this is taken without trying Tutte.
constexpr double kGoodStart = 1.05;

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

uint32_t findRoot(std::vector<uint32_t>& parent, uint32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

// Boundary loops of a face set over `vertex_count` vertices: halfedges without an opposite halfedge, chained.
std::vector<std::vector<uint32_t>> boundaryLoops(const std::vector<Face>& faces, size_t vertex_count) {
  struct Half {
    uint32_t a, b, h;
  };
  std::vector<Half> halves;
  halves.reserve(faces.size() * 3);
  for (uint32_t f = 0; f < faces.size(); ++f)
    for (uint32_t k = 0; k < 3; ++k) halves.push_back({faces[f][k], faces[f][(k + 1) % 3], 3 * f + k});
  auto key = [](const Half& e) { return std::make_tuple(std::min(e.a, e.b), std::max(e.a, e.b), e.h); };
  std::vector<Half> sorted = halves;
  std::sort(sorted.begin(), sorted.end(), [&](const Half& x, const Half& y) { return key(x) < key(y); });
  std::vector<uint8_t> matched(halves.size(), 0);
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j < sorted.size() && std::min(sorted[j].a, sorted[j].b) == std::min(sorted[i].a, sorted[i].b) &&
           std::max(sorted[j].a, sorted[j].b) == std::max(sorted[i].a, sorted[i].b))
      ++j;
    if (j - i == 2 && sorted[i].a == sorted[i + 1].b) matched[sorted[i].h] = matched[sorted[i + 1].h] = 1;
    i = j;
  }
  std::vector<uint32_t> out_offsets(vertex_count + 1, 0);
  for (const Half& e : halves)
    if (!matched[e.h]) ++out_offsets[e.a + 1];
  for (size_t v = 0; v < vertex_count; ++v) out_offsets[v + 1] += out_offsets[v];
  std::vector<uint32_t> out(out_offsets.back()), fill(out_offsets.begin(), out_offsets.end() - 1);
  for (const Half& e : halves)
    if (!matched[e.h]) out[fill[e.a]++] = e.h;
  std::vector<uint8_t> used(halves.size(), 0);
  std::vector<std::vector<uint32_t>> loops;
  for (const Half& start : halves) {
    if (matched[start.h] || used[start.h]) continue;
    std::vector<uint32_t> loop;
    uint32_t h = start.h;
    while (h != 0xFFFFFFFFu && !used[h]) {
      used[h] = 1;
      loop.push_back(halves[h].a);
      uint32_t v = halves[h].b, next = 0xFFFFFFFFu;
      for (uint32_t i = out_offsets[v]; i < out_offsets[v + 1]; ++i)
        if (!used[out[i]]) {
          next = out[i];
          break;
        }
      h = next;
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

LocalChart makeLocalChart(const Mesh& mesh, const Chart& chart) {
  LocalChart c;
  const size_t nf = chart.faces.size();
  // Join corners across chart-interior edges (exactly two chart faces of opposite orientation).
  struct EdgeUse {
    uint32_t lo, hi, corner;
  };
  std::vector<EdgeUse> uses;
  uses.reserve(nf * 3);
  for (uint32_t i = 0; i < nf; ++i) {
    const Face& f = mesh.faces[chart.faces[i]];
    for (uint32_t k = 0; k < 3; ++k)
      uses.push_back({std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]), 3 * i + k});
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
    return std::tie(a.lo, a.hi, a.corner) < std::tie(b.lo, b.hi, b.corner);
  });
  std::vector<uint32_t> parent(nf * 3);
  for (uint32_t i = 0; i < parent.size(); ++i) parent[i] = i;
  auto corner_vertex = [&](uint32_t corner) { return mesh.faces[chart.faces[corner / 3]][corner % 3]; };
  auto next_corner = [](uint32_t corner) { return corner % 3 == 2 ? corner - 2 : corner + 1; };
  auto unite = [&](uint32_t a, uint32_t b) {
    a = findRoot(parent, a);
    b = findRoot(parent, b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    if (j - i == 2) {
      uint32_t h0 = uses[i].corner, h1 = uses[i + 1].corner;
      if (corner_vertex(h0) == corner_vertex(next_corner(h1))) {
        unite(h0, next_corner(h1));
        unite(next_corner(h0), h1);
      }
    }
    i = j;
  }
  std::vector<uint32_t> local(nf * 3, 0xFFFFFFFFu);
  c.faces.resize(nf);
  for (uint32_t corner = 0; corner < nf * 3; ++corner) {
    uint32_t r = findRoot(parent, corner);
    if (local[r] == 0xFFFFFFFFu) {
      local[r] = static_cast<uint32_t>(c.vertices.size());
      c.vertices.push_back(corner_vertex(corner));
      c.positions.push_back(mesh.positions[corner_vertex(corner)]);
    }
    c.faces[corner / 3][corner % 3] = local[r];
  }
  c.loops = boundaryLoops(c.faces, c.vertices.size());
  c.on_boundary.assign(c.vertices.size(), 0);
  double best = -1;
  for (size_t l = 0; l < c.loops.size(); ++l) {
    double len = 0;
    for (size_t i = 0; i < c.loops[l].size(); ++i) {
      c.on_boundary[c.loops[l][i]] = 1;
      len += length(c.positions[c.loops[l][(i + 1) % c.loops[l].size()]] - c.positions[c.loops[l][i]]);
    }
    if (len > best) {
      best = len;
      c.outer_loop = l;
    }
  }
  return c;
}

// Per triangle: surface area and the coefficients of J = dUV/dX (X: an isometric 2D frame of the triangle):
// J[r][c] = Σ_m g[m][c] · uv_m[r].
struct Frame {
  double area = 0;
  double g[3][2] = {};
};

std::vector<Frame> makeFrames(const LocalChart& c) {
  std::vector<Frame> frames(c.faces.size());
  double total = 0;
  for (const Face& f : c.faces)
    total += 0.5 * length(cross(c.positions[f[1]] - c.positions[f[0]], c.positions[f[2]] - c.positions[f[0]]));
  // Triangles below this fraction of the mean area carry no energy (their frame is numerically undefined);
  // their orientation is still kept positive by the line search.
  const double min_area = 1e-12 * total / std::max<size_t>(1, c.faces.size());
  for (size_t t = 0; t < c.faces.size(); ++t) {
    const Face& f = c.faces[t];
    Vec3 e1 = c.positions[f[1]] - c.positions[f[0]], e2 = c.positions[f[2]] - c.positions[f[0]];
    double x2 = length(e1), area2 = length(cross(e1, e2));
    Frame& fr = frames[t];
    if (x2 <= 0 || 0.5 * area2 <= min_area) continue;
    double x3 = dot(e1, e2) / x2, y3 = area2 / x2;
    // Inverse of [[x2, x3], [0, y3]].
    double p00 = 1 / x2, p01 = -x3 / (x2 * y3), p11 = 1 / y3;
    fr.area = 0.5 * area2;
    fr.g[1][0] = p00;
    fr.g[1][1] = p01;
    fr.g[2][0] = 0;
    fr.g[2][1] = p11;
    fr.g[0][0] = -p00;
    fr.g[0][1] = -(p01 + p11);
  }
  return frames;
}

struct Jac {
  double a, b, c, d;  // [[a, b], [c, d]]
};

Jac jacobian(const Frame& fr, const Face& f, const double* x) {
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

double uvCross(const Face& f, const double* x) {
  double ax = x[2 * f[1]] - x[2 * f[0]], ay = x[2 * f[1] + 1] - x[2 * f[0] + 1];
  double bx = x[2 * f[2]] - x[2 * f[0]], by = x[2 * f[2] + 1] - x[2 * f[0] + 1];
  return ax * by - ay * bx;
}

// ψ = |J|²/(2 det²) + det = (σ1⁻² + σ2⁻²)/2 + σ1σ2; +inf for det <= 0.
double psi(const Jac& j) {
  double det = j.a * j.d - j.b * j.c;
  if (!(det > 0)) return std::numeric_limits<double>::infinity();
  double fro = j.a * j.a + j.b * j.b + j.c * j.c + j.d * j.d;
  return fro / (2 * det * det) + det;
}

double energy(const LocalChart& c, const std::vector<Frame>& frames, const double* x) {
  double e = 0;
  for (size_t t = 0; t < c.faces.size(); ++t) {
    if (!(uvCross(c.faces[t], x) > 0)) return std::numeric_limits<double>::infinity();
    if (frames[t].area > 0) e += frames[t].area * psi(jacobian(frames[t], c.faces[t], x));
  }
  return e;
}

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

// Boundary self-contact of one chart's uv: pairs of boundary edges that touch or cross (non-adjacent, or
// adjacent and folded onto each other), via a uniform grid over the boundary edges.
size_t boundaryCrossings(const std::vector<std::vector<uint32_t>>& loops, const double* x) {
  struct Seg {
    uint32_t a, b;
  };
  std::vector<Seg> segs;
  for (const auto& loop : loops)
    for (size_t i = 0; i < loop.size(); ++i) segs.push_back({loop[i], loop[(i + 1) % loop.size()]});
  if (segs.size() < 2) return 0;
  auto px = [&](uint32_t v) { return Vec2{x[2 * v], x[2 * v + 1]}; };
  double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
  for (const Seg& s : segs) {
    Vec2 p = px(s.a);
    lox = std::min(lox, p.x);
    loy = std::min(loy, p.y);
    hix = std::max(hix, p.x);
    hiy = std::max(hiy, p.y);
  }
  const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(segs.size()))));
  const double wx = std::max(hix - lox, 1e-300), wy = std::max(hiy - loy, 1e-300);
  auto cell = [&](double v, double lo, double w) { return std::clamp(static_cast<int>((v - lo) / w * g), 0, g - 1); };
  std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(g) * g);
  for (uint32_t i = 0; i < segs.size(); ++i) {
    Vec2 p = px(segs[i].a), q = px(segs[i].b);
    int x0 = cell(std::min(p.x, q.x), lox, wx), x1 = cell(std::max(p.x, q.x), lox, wx);
    int y0 = cell(std::min(p.y, q.y), loy, wy), y1 = cell(std::max(p.y, q.y), loy, wy);
    for (int cy = y0; cy <= y1; ++cy)
      for (int cx = x0; cx <= x1; ++cx) grid[static_cast<size_t>(cy) * g + cx].push_back(i);
  }
  auto orient = [](Vec2 a, Vec2 b, Vec2 c) { return cross(b - a, c - a); };
  auto on_segment = [](Vec2 a, Vec2 b, Vec2 p) {
    return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
           p.y <= std::max(a.y, b.y);
  };
  std::vector<std::pair<uint32_t, uint32_t>> hits;
  for (const auto& bucket : grid)
    for (size_t i = 0; i < bucket.size(); ++i)
      for (size_t j = i + 1; j < bucket.size(); ++j) {
        const Seg& s = segs[bucket[i]];
        const Seg& t = segs[bucket[j]];
        Vec2 p1 = px(s.a), p2 = px(s.b), q1 = px(t.a), q2 = px(t.b);
        bool hit = false;
        bool share_a = s.a == t.a || s.a == t.b, share_b = s.b == t.a || s.b == t.b;
        if (share_a && share_b) {
          hit = false;  // a two-edge loop: only possible for degenerate input
        } else if (share_a || share_b) {
          // Adjacent: overlapping only when folded back onto each other.
          uint32_t common = share_a ? s.a : s.b;
          uint32_t u = s.a == common ? s.b : s.a, w = t.a == common ? t.b : t.a;
          Vec2 c0 = px(common), du = px(u) - c0, dw = px(w) - c0;
          hit = cross(du, dw) == 0 && dot(du, dw) > 0;
        } else {
          double o1 = orient(p1, p2, q1), o2 = orient(p1, p2, q2), o3 = orient(q1, q2, p1), o4 = orient(q1, q2, p2);
          if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) hit = true;
          else if (o1 == 0 && on_segment(p1, p2, q1)) hit = true;
          else if (o2 == 0 && on_segment(p1, p2, q2)) hit = true;
          else if (o3 == 0 && on_segment(q1, q2, p1)) hit = true;
          else if (o4 == 0 && on_segment(q1, q2, p2)) hit = true;
        }
        if (hit) hits.emplace_back(std::min(bucket[i], bucket[j]), std::max(bucket[i], bucket[j]));
      }
  std::sort(hits.begin(), hits.end());
  return static_cast<size_t>(std::unique(hits.begin(), hits.end()) - hits.begin());
}

// Vertices whose uv angle sum is >= 2π on the boundary, or not 2π inside (checked only when `interior`).
size_t angleViolations(const std::vector<Face>& faces, const std::vector<uint8_t>& on_boundary, const double* x,
                       bool interior) {
  std::vector<double> sum(on_boundary.size(), 0);
  for (const Face& f : faces)
    for (int k = 0; k < 3; ++k) {
      uint32_t v = f[k], a = f[(k + 1) % 3], b = f[(k + 2) % 3];
      if (!interior && !on_boundary[v]) continue;
      Vec2 p{x[2 * v], x[2 * v + 1]};
      Vec2 da = Vec2{x[2 * a], x[2 * a + 1]} - p, db = Vec2{x[2 * b], x[2 * b + 1]} - p;
      sum[v] += std::atan2(cross(da, db), dot(da, db));
    }
  size_t bad = 0;
  for (size_t v = 0; v < sum.size(); ++v) {
    if (on_boundary[v]) bad += sum[v] >= 2 * kPi - 1e-9;
    else if (interior) bad += std::abs(sum[v] - 2 * kPi) > 1e-6;
  }
  return bad;
}

size_t countFlips(const std::vector<Face>& faces, const double* x) {
  size_t n = 0;
  for (const Face& f : faces) n += !(uvCross(f, x) > 0);
  return n;
}

// Boundary barrier (after Smith and Schaefer 2015): for a boundary vertex p closer than ε to a boundary edge
// (a, b) that neither contains p nor its loop neighbours, w·(ε/d − 1)². It lets the boundary slide along
// itself instead of stalling the line search at contact. Candidates come from a uniform grid of cell ≥ ε.
class BoundaryBarrier {
 public:
  BoundaryBarrier(const LocalChart& c, double eps, double weight) : eps_(eps), weight_(weight) {
    prev_.assign(c.vertices.size(), kNone);
    next_.assign(c.vertices.size(), kNone);
    for (const auto& loop : c.loops)
      for (size_t i = 0; i < loop.size(); ++i) {
        uint32_t a = loop[i], b = loop[(i + 1) % loop.size()];
        segs_.push_back({a, b});
        next_[a] = b;
        prev_[b] = a;
        verts_.push_back(a);
      }
  }

  // fn(p, a, b, d, grad[6] of d with respect to (p, a, b)) for every active pair.
  template <class Fn>
  void forPairs(const double* x, Fn&& fn) const {
    if (segs_.size() < 4 || !(eps_ > 0)) return;
    double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
    for (uint32_t v : verts_) {
      lox = std::min(lox, x[2 * v]);
      hix = std::max(hix, x[2 * v]);
      loy = std::min(loy, x[2 * v + 1]);
      hiy = std::max(hiy, x[2 * v + 1]);
    }
    const double cell = std::max({eps_, (hix - lox) / 256, (hiy - loy) / 256});
    const int gx = static_cast<int>((hix - lox) / cell) + 1, gy = static_cast<int>((hiy - loy) / cell) + 1;
    auto cx = [&](double v) { return std::clamp(static_cast<int>((v - lox) / cell), 0, gx - 1); };
    auto cy = [&](double v) { return std::clamp(static_cast<int>((v - loy) / cell), 0, gy - 1); };
    std::vector<uint32_t> count(static_cast<size_t>(gx) * gy + 1, 0);
    auto each_cell = [&](uint32_t i, auto&& visit) {
      uint32_t a = segs_[i][0], b = segs_[i][1];
      int x0 = cx(std::min(x[2 * a], x[2 * b])), x1 = cx(std::max(x[2 * a], x[2 * b]));
      int y0 = cy(std::min(x[2 * a + 1], x[2 * b + 1])), y1 = cy(std::max(x[2 * a + 1], x[2 * b + 1]));
      for (int y = y0; y <= y1; ++y)
        for (int xx = x0; xx <= x1; ++xx) visit(static_cast<size_t>(y) * gx + xx);
    };
    for (uint32_t i = 0; i < segs_.size(); ++i) each_cell(i, [&](size_t k) { ++count[k + 1]; });
    for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
    std::vector<uint32_t> items(count.back()), fill(count.begin(), count.end() - 1);
    for (uint32_t i = 0; i < segs_.size(); ++i) each_cell(i, [&](size_t k) { items[fill[k]++] = i; });
    std::vector<uint32_t> seen(segs_.size(), kNone);
    for (uint32_t p : verts_) {
      double px = x[2 * p], py = x[2 * p + 1];
      int x0 = cx(px - eps_), x1 = cx(px + eps_), y0 = cy(py - eps_), y1 = cy(py + eps_);
      for (int y = y0; y <= y1; ++y)
        for (int xx = x0; xx <= x1; ++xx) {
          size_t k = static_cast<size_t>(y) * gx + xx;
          for (uint32_t j = count[k]; j < count[k + 1]; ++j) {
            uint32_t si = items[j];
            if (seen[si] == p) continue;
            seen[si] = p;
            uint32_t a = segs_[si][0], b = segs_[si][1];
            if (a == p || b == p || a == prev_[p] || b == next_[p] || a == next_[p] || b == prev_[p]) continue;
            double ex = x[2 * b] - x[2 * a], ey = x[2 * b + 1] - x[2 * a + 1];
            double rx = px - x[2 * a], ry = py - x[2 * a + 1];
            double len2 = ex * ex + ey * ey;
            double t = len2 > 0 ? (rx * ex + ry * ey) / len2 : 0;
            double grad[6] = {};
            double d;
            if (t <= 0 || t >= 1) {
              uint32_t q = t <= 0 ? a : b;
              double qx = px - x[2 * q], qy = py - x[2 * q + 1];
              d = std::hypot(qx, qy);
              if (!(d < eps_) || !(d > 0)) continue;
              int o = q == a ? 2 : 4;
              grad[0] = qx / d, grad[1] = qy / d, grad[o] = -qx / d, grad[o + 1] = -qy / d;
            } else {
              double len = std::sqrt(len2), cr = ex * ry - ey * rx, sg = cr >= 0 ? 1 : -1;
              d = sg * cr / len;
              if (!(d < eps_) || !(d > 0)) continue;
              // ∂cr/∂p = (−ey, ex), ∂cr/∂b = (ry, −rx), ∂cr/∂a = −(∂p + ∂b); ∂len/∂b = e/len = −∂len/∂a.
              double cpx = -ey, cpy = ex, cbx = ry, cby = -rx;
              double cax = -(cpx + cbx), cay = -(cpy + cby);
              double k1 = sg / len, k2 = sg * cr / (len2 * len);
              grad[0] = k1 * cpx, grad[1] = k1 * cpy;
              grad[2] = k1 * cax + k2 * ex, grad[3] = k1 * cay + k2 * ey;
              grad[4] = k1 * cbx - k2 * ex, grad[5] = k1 * cby - k2 * ey;
            }
            fn(p, a, b, d, grad);
          }
        }
    }
  }

  // fn(p, exterior angle, grad[6] of it with respect to (p, prev, next)) for boundary vertices whose exterior
  // angle 2π − Σ uv angles is below kAngleReach (valid while the vertex's angle sum is below 2π).
  template <class Fn>
  void forCorners(const double* x, Fn&& fn) const {
    for (uint32_t p : verts_) {
      uint32_t q = prev_[p], n = next_[p];
      if (q == kNone || n == kNone || q == n) continue;
      double ux = x[2 * q] - x[2 * p], uy = x[2 * q + 1] - x[2 * p + 1];
      double wx = x[2 * n] - x[2 * p], wy = x[2 * n + 1] - x[2 * p + 1];
      double ext = std::atan2(ux * wy - uy * wx, ux * wx + uy * wy);
      if (ext < 0) ext += 2 * kPi;
      if (!(ext < kAngleReach) || !(ext > 0)) continue;
      double u2 = ux * ux + uy * uy, w2 = wx * wx + wy * wy;
      double grad[6];
      grad[4] = -wy / w2, grad[5] = wx / w2;
      grad[2] = uy / u2, grad[3] = -ux / u2;
      grad[0] = -(grad[2] + grad[4]), grad[1] = -(grad[3] + grad[5]);
      fn(p, q, n, ext, grad);
    }
  }

  // Continuous collision check along x + t·dx, t in [0, t_limit]: the first t at which a boundary vertex meets
  // a boundary edge not containing it, or two consecutive boundary edges fold onto each other (both are the
  // zeros of a quadratic cross product). Returns t_limit when nothing meets.
  double contactStep(const double* x, const double* dx, double t_limit) const {
    double t_hit = t_limit;
    auto first_root = [&](double qa, double qb, double qc, auto&& valid) {
      double roots[2];
      int count = 0;
      if (std::abs(qa) <= 1e-14 * (std::abs(qb) + std::abs(qc))) {
        if (qb != 0) roots[count++] = -qc / qb;
      } else {
        double disc = qb * qb - 4 * qa * qc;
        if (disc < 0) return;
        double sq = std::sqrt(disc), q = -0.5 * (qb + (qb >= 0 ? sq : -sq));
        roots[count++] = q / qa;
        if (q != 0) roots[count++] = qc / q;
      }
      if (count == 2 && roots[1] < roots[0]) std::swap(roots[0], roots[1]);
      for (int i = 0; i < count; ++i)
        if (roots[i] >= 0 && roots[i] < t_hit && valid(roots[i])) {
          t_hit = roots[i];
          return;
        }
    };
    auto pos = [&](uint32_t v, double t) { return Vec2{x[2 * v] + t * dx[2 * v], x[2 * v + 1] + t * dx[2 * v + 1]}; };
    auto vel = [&](uint32_t v) { return Vec2{dx[2 * v], dx[2 * v + 1]}; };
    // Folds of consecutive edges: cross(u(t), w(t)) = 0 with u, w pointing the same way.
    for (uint32_t p : verts_) {
      uint32_t q = prev_[p], n = next_[p];
      if (q == kNone || n == kNone || q == n) continue;
      Vec2 u0 = pos(q, 0) - pos(p, 0), w0 = pos(n, 0) - pos(p, 0), du = vel(q) - vel(p), dw = vel(n) - vel(p);
      first_root(cross(du, dw), cross(u0, dw) + cross(du, w0), cross(u0, w0), [&](double t) {
        return dot(u0 + du * t, w0 + dw * t) > 0;
      });
    }
    // Vertex against edge, candidates from a grid over the swept boxes of the edges.
    if (segs_.size() < 4) return t_hit;
    const double t1 = t_limit;
    double lox = std::numeric_limits<double>::infinity(), loy = lox, hix = -lox, hiy = -lox;
    for (uint32_t v : verts_) {
      Vec2 a = pos(v, 0), b = pos(v, t1);
      lox = std::min({lox, a.x, b.x});
      hix = std::max({hix, a.x, b.x});
      loy = std::min({loy, a.y, b.y});
      hiy = std::max({hiy, a.y, b.y});
    }
    const int g = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(segs_.size()))));
    const double wx = std::max(hix - lox, 1e-300), wy = std::max(hiy - loy, 1e-300);
    auto cx = [&](double v) { return std::clamp(static_cast<int>((v - lox) / wx * g), 0, g - 1); };
    auto cy = [&](double v) { return std::clamp(static_cast<int>((v - loy) / wy * g), 0, g - 1); };
    std::vector<std::vector<uint32_t>> grid(static_cast<size_t>(g) * g);
    for (uint32_t i = 0; i < segs_.size(); ++i) {
      Vec2 pts[4] = {pos(segs_[i][0], 0), pos(segs_[i][0], t1), pos(segs_[i][1], 0), pos(segs_[i][1], t1)};
      double x0 = pts[0].x, x1 = pts[0].x, y0 = pts[0].y, y1 = pts[0].y;
      for (const Vec2& pt : pts) x0 = std::min(x0, pt.x), x1 = std::max(x1, pt.x), y0 = std::min(y0, pt.y), y1 = std::max(y1, pt.y);
      for (int yy = cy(y0); yy <= cy(y1); ++yy)
        for (int xx = cx(x0); xx <= cx(x1); ++xx) grid[static_cast<size_t>(yy) * g + xx].push_back(i);
    }
    std::vector<uint32_t> seen(segs_.size(), kNone);
    for (uint32_t p : verts_) {
      Vec2 p0 = pos(p, 0), p1 = pos(p, t1);
      for (int yy = cy(std::min(p0.y, p1.y)); yy <= cy(std::max(p0.y, p1.y)); ++yy)
        for (int xx = cx(std::min(p0.x, p1.x)); xx <= cx(std::max(p0.x, p1.x)); ++xx)
          for (uint32_t si : grid[static_cast<size_t>(yy) * g + xx]) {
            if (seen[si] == p) continue;
            seen[si] = p;
            uint32_t a = segs_[si][0], b = segs_[si][1];
            if (a == p || b == p) continue;
            Vec2 e0 = pos(b, 0) - pos(a, 0), r0 = p0 - pos(a, 0), de = vel(b) - vel(a), dr = vel(p) - vel(a);
            first_root(cross(de, dr), cross(e0, dr) + cross(de, r0), cross(e0, r0), [&](double t) {
              Vec2 e = e0 + de * t, r = r0 + dr * t;
              double l2 = dot(e, e), sp = dot(r, e);
              return l2 > 0 && sp >= 0 && sp <= l2;
            });
          }
    }
    return t_hit;
  }

  double energy(const double* x) const {
    double e = 0;
    forCorners(x, [&](uint32_t, uint32_t, uint32_t, double a, const double*) {
      double r = kAngleReach / a - 1;
      e += weight_ * r * r;
    });
    forPairs(x, [&](uint32_t, uint32_t, uint32_t, double d, const double*) {
      double r = eps_ / d - 1;
      e += weight_ * r * r;
    });
    return e;
  }

  // Adds the gradient; hands each term's Gauss-Newton Hessian E''·∇d∇dᵀ to add_term(vertices[3], ∇d[6], E'').
  template <class AddTerm>
  void addDerivatives(const double* x, Eigen::VectorXd& grad, AddTerm&& add_term) const {
    auto add = [&](double reach, uint32_t p, uint32_t a, uint32_t b, double d, const double* g) {
      double r = reach / d - 1;
      double de = -2 * weight_ * r * reach / (d * d);
      double dde = 2 * weight_ * (reach * reach / (d * d * d * d) + 2 * r * reach / (d * d * d));
      const uint32_t vs[3] = {p, a, b};
      for (int k = 0; k < 3; ++k) {
        grad[2 * vs[k]] += de * g[2 * k];
        grad[2 * vs[k] + 1] += de * g[2 * k + 1];
      }
      add_term(vs, g, dde);
    };
    forPairs(x, [&](uint32_t p, uint32_t a, uint32_t b, double d, const double* g) { add(eps_, p, a, b, d, g); });
    forCorners(x, [&](uint32_t p, uint32_t a, uint32_t b, double d, const double* g) { add(kAngleReach, p, a, b, d, g); });
  }

 private:
  static constexpr uint32_t kNone = 0xFFFFFFFFu;
  double eps_, weight_;
  std::vector<std::array<uint32_t, 2>> segs_;
  std::vector<uint32_t> verts_, prev_, next_;
};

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
    for (size_t v = 0; v < c.vertices.size(); ++v) uv_slot_[v] = slot(static_cast<int>(2 * v + 1), static_cast<int>(2 * v));
    llt_.analyzePattern(h_);
  }

  // Gradient and PSD-projected Hessian of Σ A ψ. Returns false when the factorization fails.
  bool direction(const double* x, Eigen::VectorXd& grad, Eigen::VectorXd& dx) {
    const size_t n = 2 * c_.vertices.size();
    grad.setZero(static_cast<Eigen::Index>(n));
    double* hv = h_.valuePtr();
    std::fill(hv, hv + h_.nonZeros(), 0.0);
    double trace = 0;
    for (size_t t = 0; t < c_.faces.size(); ++t) {
      const Frame& fr = frames_[t];
      if (fr.area <= 0) continue;
      const Face& f = c_.faces[t];
      Jac j = jacobian(fr, f, x);
      // Closed-form 2×2 SVD J = R(phi) diag(s1, s2) R(theta), det > 0 so s2 > 0.
      double e = (j.a + j.d) / 2, ff = (j.a - j.d) / 2, gg = (j.c + j.b) / 2, hh = (j.c - j.b) / 2;
      double q = std::sqrt(e * e + hh * hh), r = std::sqrt(ff * ff + gg * gg);
      double s1 = q + r, s2 = q - r;
      // a1 = atan2(gg, ff), a2 = atan2(hh, e), phi = (a1 + a2)/2, theta = phi − a1, without trigonometry
      // (the half-angle branch flips U and W together, which leaves every U·M·W unchanged).
      double c1 = r > 0 ? ff / r : 1, s1a = r > 0 ? gg / r : 0, c2 = e / q, s2a = hh / q;
      double cx = c1 * c2 - s1a * s2a, sx = s1a * c2 + c1 * s2a;
      double hx = 1 + cx, hn = std::sqrt(hx * hx + sx * sx);
      double cu = hn > 1e-12 ? hx / hn : 0, su = hn > 1e-12 ? sx / hn : 1;
      double cv = cu * c1 + su * s1a, sv = su * c1 - cu * s1a;
      // U = [[cu, -su], [su, cu]], W = R(theta) = [[cv, -sv], [sv, cv]]; J = U diag(s) W.
      auto mat = [&](double m00, double m01, double m10, double m11, double out[2][2]) {
        // U · [[m00, m01], [m10, m11]] · W
        double t00 = cu * m00 - su * m10, t01 = cu * m01 - su * m11;
        double t10 = su * m00 + cu * m10, t11 = su * m01 + cu * m11;
        out[0][0] = t00 * cv + t01 * sv;
        out[0][1] = -t00 * sv + t01 * cv;
        out[1][0] = t10 * cv + t11 * sv;
        out[1][1] = -t10 * sv + t11 * cv;
      };
      double i1 = 1 / s1, i2 = 1 / s2;
      double psi1 = -i1 * i1 * i1 + s2, psi2 = -i2 * i2 * i2 + s1;
      double pg[2][2];
      mat(psi1, 0, 0, psi2, pg);
      double w = fr.area;
      for (int m = 0; m < 3; ++m)
        for (int rr = 0; rr < 2; ++rr)
          grad[2 * f[m] + rr] += w * (pg[rr][0] * fr.g[m][0] + pg[rr][1] * fr.g[m][1]);
      // Eigensystem of ∇²ψ(J): twist and flip modes, and the 2×2 Hessian in (s1, s2).
      double p3 = i1 * i1 * i1 * i2 * i2 * i2;
      double twist = 1 - (s1 * s1 - s1 * s2 + s2 * s2) * p3;
      double flip = (s1 * s1 + s1 * s2 + s2 * s2) * p3 - 1;
      double h11 = 3 * i1 * i1 * i1 * i1, h22 = 3 * i2 * i2 * i2 * i2, h12 = 1;
      double mean = (h11 + h22) / 2, rad = std::sqrt(0.25 * (h11 - h22) * (h11 - h22) + h12 * h12);
      double l1 = mean + rad, l2 = mean - rad;
      // Eigenvector of [[h11, h12], [h12, h22]] for l1.
      double ex = h12, ey = l1 - h11;
      double en = std::sqrt(ex * ex + ey * ey);
      if (en < 1e-300) ex = 1, ey = 0;
      else ex /= en, ey /= en;
      struct Mode {
        double lambda;
        double m[2][2];
      } modes[4];
      const double k = 1 / std::sqrt(2.0);
      modes[0].lambda = twist;
      mat(0, -k, k, 0, modes[0].m);
      modes[1].lambda = flip;
      mat(0, k, k, 0, modes[1].m);
      modes[2].lambda = l1;
      mat(ex, 0, 0, ey, modes[2].m);
      modes[3].lambda = l2;
      mat(-ey, 0, 0, ex, modes[3].m);
      double local[21] = {};
      for (const Mode& md : modes) {
        if (md.lambda <= 0) continue;
        double nv[6];
        for (int m = 0; m < 3; ++m)
          for (int rr = 0; rr < 2; ++rr) nv[2 * m + rr] = md.m[rr][0] * fr.g[m][0] + md.m[rr][1] * fr.g[m][1];
        int s = 0;
        for (int p = 0; p < 6; ++p)
          for (int qq = p; qq < 6; ++qq) local[s++] += w * md.lambda * nv[p] * nv[qq];
      }
      for (int s = 0; s < 21; ++s) hv[slots_[t][s]] += local[s];
    }
    extra_.clear();
    barrier_.addDerivatives(x, grad, [&](const uint32_t* vs, const double* g, double dde) {
      for (int p = 0; p < 6; ++p)
        for (int q = 0; q < 6; ++q) {
          int row = static_cast<int>(2 * vs[p / 2] + p % 2), col = static_cast<int>(2 * vs[q / 2] + q % 2);
          if (row >= col) extra_.emplace_back(row, col, dde * g[p] * g[q]);
        }
    });
    for (size_t i = 0; i < n; ++i) trace += hv[diag_[i]];
    // Regularization: the energy is invariant to translation (and nearly to rotation near the optimum).
    double reg = 1e-9 * trace / static_cast<double>(std::max<size_t>(1, n));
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

 private:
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
        if (fq >= 0) trip.emplace_back(fp, fq, v);
        else rhs[fp] -= v * x[dof[q]];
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

// Tutte embedding, outer loop on a circle by arc length (circumference = its surface length); other
// vertices (inner loops included) at the weighted mean of their neighbours.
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
      trip.erase(std::remove_if(trip.begin(), trip.end(), [&](const auto& t) { return t.row() == static_cast<int>(i); }),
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

bool injective(const LocalChart& c, const std::vector<double>& x) {
  return countFlips(c.faces, x.data()) == 0 && boundaryCrossings(c.loops, x.data()) == 0 &&
         angleViolations(c.faces, c.on_boundary, x.data(), true) == 0;
}

std::vector<Vec2> toVec2(const std::vector<double>& x) {
  std::vector<Vec2> uv(x.size() / 2);
  for (size_t i = 0; i < uv.size(); ++i) uv[i] = {x[2 * i], x[2 * i + 1]};
  return uv;
}

ChartParam parametrizeChart(const Mesh& mesh, const Chart& chart, const ParametrizeOptions& options) {
  ChartParam out;
  LocalChart c = makeLocalChart(mesh, chart);
  out.vertices = c.vertices;
  out.faces = c.faces;
  std::vector<Frame> frames = makeFrames(c);
  for (const Frame& fr : frames) out.surface_area += fr.area;
  std::vector<double> x;
  bool have_start = false;
  if (!c.loops.empty()) {
    // Candidates: LSCM when injective; else (or when LSCM is far from isometric) Tutte on an ellipse with
    // LSCM's principal axes; Tutte on a circle, uniform weights last. The one of least stretch starts.
    double best = std::numeric_limits<double>::infinity();
    std::vector<double> lscm, candidate;
    bool have_lscm = options.lscm_start && lscmStart(c, frames, lscm);
    if (have_lscm && injective(c, lscm)) {
      best = measureStretch(c.positions, toVec2(lscm), c.faces).l2;
      x = lscm;
      have_start = true;
      out.started_from_lscm = true;
    }
    if (!(best < kGoodStart)) {
      Ellipse shape = have_lscm ? fitEllipse(lscm) : Ellipse{};
      if (tutteStart(c, true, shape, candidate) && countFlips(c.faces, candidate.data()) == 0) {
        double l2 = measureStretch(c.positions, toVec2(candidate), c.faces).l2;
        if (l2 < best) {
          best = l2;
          x = candidate;
          have_start = true;
          out.started_from_lscm = false;
        }
      }
    }
    if (!have_start && tutteStart(c, true, Ellipse{}, x) && countFlips(c.faces, x.data()) == 0) have_start = true;
    if (!have_start && tutteStart(c, false, Ellipse{}, x) && countFlips(c.faces, x.data()) == 0) have_start = true;
  }
  if (!have_start) {
    // No disk boundary or no embedding: keep whatever the last attempt gave; the flips are reported.
    if (x.size() != 2 * c.vertices.size()) x.assign(2 * c.vertices.size(), 0);
    out.uv = toVec2(x);
    out.repaired = true;
    out.fell_back = true;
    return out;
  }
  const std::vector<double> start = x;
  out.start_l2_stretch = measureStretch(c.positions, toVec2(start), c.faces).l2;

  // Start at the optimal scale's order of magnitude (uv area = surface area) so ε is in surface units.
  {
    double uv_area = 0;
    for (const Face& f : c.faces) uv_area += 0.5 * uvCross(f, x.data());
    if (uv_area > 0 && out.surface_area > 0)
      for (double& v : x) v *= std::sqrt(out.surface_area / uv_area);
  }
  double boundary_length = 0;
  size_t boundary_edges = 0;
  for (const auto& loop : c.loops)
    for (size_t i = 0; i < loop.size(); ++i, ++boundary_edges)
      boundary_length += length(c.positions[loop[(i + 1) % loop.size()]] - c.positions[loop[i]]);
  const double eps = kBarrierReach * boundary_length / static_cast<double>(std::max<size_t>(1, boundary_edges));
  const BoundaryBarrier barrier(c, eps, kBarrierWeight * out.surface_area / static_cast<double>(std::max<size_t>(1, boundary_edges)));
  auto total_energy = [&](const double* y) {
    double e = energy(c, frames, y);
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
      out.capped = true;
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
        out.capped = true;
      }
      t *= 0.5;
    }
    if (!accepted) break;
    x.swap(trial);
    out.iterations = it + 1;
    double decrease = (f - f_new) / f;
    f = f_new;
    if (decrease < options.tolerance) break;
  }
  if (!injective(c, x)) {
    x = start;
    out.fell_back = true;
  }
  out.repaired = out.capped || out.fell_back;
  out.uv = toVec2(x);
  return out;
}

}  // namespace

StretchMetrics measureStretch(const std::vector<Vec3>& positions, const std::vector<Vec2>& uv,
                              const std::vector<Face>& faces) {
  StretchMetrics m;
  double sum_l2 = 0, sum_a3 = 0, sum_auv = 0, max_gamma = 0;
  bool degenerate = false;
  for (const Face& f : faces) {
    Vec3 q1 = positions[f[0]], q2 = positions[f[1]], q3 = positions[f[2]];
    double s1 = uv[f[0]].x, s2 = uv[f[1]].x, s3 = uv[f[2]].x;
    double t1 = uv[f[0]].y, t2 = uv[f[1]].y, t3 = uv[f[2]].y;
    double a = ((s2 - s1) * (t3 - t1) - (s3 - s1) * (t2 - t1)) / 2;
    double a3 = 0.5 * length(cross(q2 - q1, q3 - q1));
    sum_a3 += a3;
    if (!(a > 0)) ++m.flipped;
    if (a == 0) {
      if (a3 > 0) degenerate = true;
      continue;
    }
    Vec3 ss = (q1 * (t2 - t3) + q2 * (t3 - t1) + q3 * (t1 - t2)) / (2 * a);
    Vec3 st = (q1 * (s3 - s2) + q2 * (s1 - s3) + q3 * (s2 - s1)) / (2 * a);
    double sa = dot(ss, ss), sb = dot(ss, st), sc = dot(st, st);
    sum_l2 += a3 * (sa + sc) / 2;
    sum_auv += std::abs(a);
    max_gamma = std::max(max_gamma, std::sqrt(((sa + sc) + std::sqrt((sa - sc) * (sa - sc) + 4 * sb * sb)) / 2));
  }
  if (degenerate || !(sum_a3 > 0) || !(sum_auv > 0)) {
    m.l2 = m.linf = std::numeric_limits<double>::infinity();
    m.efficiency = 0;
    return m;
  }
  // Scaling uv by k with k² = Σ A3d / Σ Auv multiplies a + c by Σ Auv / Σ A3d.
  const double norm = sum_auv / sum_a3;
  m.l2 = std::sqrt(sum_l2 / sum_a3 * norm);
  m.linf = max_gamma * std::sqrt(norm);
  m.efficiency = 1 / (m.l2 * m.l2);
  return m;
}

size_t countBoundaryOverlaps(const std::vector<Vec2>& uv, const std::vector<Face>& faces) {
  std::vector<double> x(2 * uv.size());
  for (size_t i = 0; i < uv.size(); ++i) x[2 * i] = uv[i].x, x[2 * i + 1] = uv[i].y;
  auto loops = boundaryLoops(faces, uv.size());
  std::vector<uint8_t> on_boundary(uv.size(), 0);
  for (const auto& loop : loops)
    for (uint32_t v : loop) on_boundary[v] = 1;
  return boundaryCrossings(loops, x.data()) + angleViolations(faces, on_boundary, x.data(), true);
}

namespace {

// Rotates uv so the chart's minimum-area bounding rectangle is axis-aligned (rotating calipers on the convex
// hull: the optimal rectangle has a side on a hull edge). Ties go to the first hull edge from the lowest point.
void alignBoundingBox(std::vector<Vec2>& uv) {
  if (uv.size() < 3) return;
  std::vector<Vec2> pts = uv, hull;
  std::sort(pts.begin(), pts.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  hull.reserve(pts.size() + 1);
  for (int pass = 0; pass < 2; ++pass) {  // Andrew's monotone chain: lower hull, then upper hull
    const size_t base = hull.size();
    for (const Vec2& p : pts) {
      while (hull.size() >= base + 2 && cross(hull.back() - hull[hull.size() - 2], p - hull[hull.size() - 2]) <= 0)
        hull.pop_back();
      hull.push_back(p);
    }
    hull.pop_back();
    std::reverse(pts.begin(), pts.end());
  }
  if (hull.size() < 3) return;
  double best_area = std::numeric_limits<double>::infinity(), best_c = 1, best_s = 0;
  for (size_t e = 0; e < hull.size(); ++e) {
    Vec2 d = hull[(e + 1) % hull.size()] - hull[e];
    double len = std::sqrt(dot(d, d));
    if (!(len > 0)) continue;
    double c = d.x / len, s = d.y / len;  // rotating by -angle(d) puts this edge on the x axis
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const Vec2& p : hull) {
      double x = c * p.x + s * p.y, y = -s * p.x + c * p.y;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    // A relative margin so rounding between nearly equal rectangles does not decide.
    double a = (x1 - x0) * (y1 - y0);
    if (a < best_area * (1 - 1e-12)) best_area = a, best_c = c, best_s = s;
  }
  for (Vec2& p : uv) p = {best_c * p.x + best_s * p.y, -best_s * p.x + best_c * p.y};
}

}  // namespace

Atlas parametrize(const Mesh& mesh, const Charts& charts, const ParametrizeOptions& options, Progress& progress,
                  ParamCache* cache) {
  Atlas atlas;
  const size_t n = charts.charts.size();
  atlas.charts.resize(n);
  progress.stage("parametrize");
  // Largest charts first so the threads finish together; results do not depend on the order.
  std::vector<uint32_t> order;
  for (uint32_t i = 0; i < n; ++i) {
    if (cache)
      if (auto hit = cache->maps.find(charts.charts[i].faces); hit != cache->maps.end()) {
        atlas.charts[i] = hit->second;
        ++cache->hits;
        continue;
      }
    order.push_back(i);
  }
  if (cache) cache->misses += order.size();
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    return charts.charts[a].faces.size() > charts.charts[b].faces.size();
  });
  const size_t todo = order.size();
  std::atomic<size_t> next{0}, done{0};
  auto work = [&](bool report) {
    for (size_t i; (i = next.fetch_add(1)) < todo;) {
      atlas.charts[order[i]] = parametrizeChart(mesh, charts.charts[order[i]], options);
      size_t d = done.fetch_add(1) + 1;
      if (report) progress.update(static_cast<double>(d) / static_cast<double>(std::max<size_t>(1, todo)));
    }
  };
  std::vector<std::thread> pool;
  const int threads = std::clamp(options.threads, 1, 64);
  for (int t = 1; t < threads && static_cast<size_t>(t) < todo; ++t) pool.emplace_back(work, false);
  work(true);
  for (auto& t : pool) t.join();
  if (cache)
    for (uint32_t i : order) cache->maps.emplace(charts.charts[i].faces, atlas.charts[i]);

  // Per-chart stretch (chart-normalized), then relative scaling: uv area_i ∝ A_i·L_i (s_i ∝ sqrt(L_i)),
  // total uv area = total surface area.
  std::vector<double> weight(n, 1);
  double total_area = 0, weighted = 0;
  for (size_t i = 0; i < n; ++i) {
    ChartParam& cp = atlas.charts[i];
    std::vector<Vec3> pos(cp.vertices.size());
    for (size_t v = 0; v < pos.size(); ++v) pos[v] = mesh.positions[cp.vertices[v]];
    StretchMetrics sm = measureStretch(pos, cp.uv, cp.faces);
    cp.l2_stretch = sm.l2;
    cp.linf_stretch = sm.linf;
    if (options.relative_scaling && std::isfinite(sm.l2)) weight[i] = sm.l2;
    total_area += cp.surface_area;
    weighted += cp.surface_area * weight[i];
  }
  for (size_t i = 0; i < n; ++i) {
    ChartParam& cp = atlas.charts[i];
    double uv_area = 0;
    for (const Face& f : cp.faces) uv_area += 0.5 * cross(cp.uv[f[1]] - cp.uv[f[0]], cp.uv[f[2]] - cp.uv[f[0]]);
    double target = weighted > 0 ? cp.surface_area * weight[i] * total_area / weighted : 0;
    double s = uv_area > 0 && target > 0 ? std::sqrt(target / uv_area) : 1;
    if (options.align_bounding_box) alignBoundingBox(cp.uv);
    Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    for (const Vec2& p : cp.uv) lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
    for (Vec2& p : cp.uv) p = (p - lo) * s;
    cp.uv_area = uv_area * s * s;
    atlas.repairs += cp.repaired;
  }
  AtlasMetrics am = measureAtlas(mesh, atlas);
  atlas.stretch_efficiency = am.efficiency;
  atlas.l2_stretch = am.l2;
  atlas.linf_stretch = am.linf;
  atlas.flipped_triangles = am.flipped;
  atlas.boundary_overlaps = am.boundary_overlaps;
  return atlas;
}

AtlasMetrics measureAtlas(const Mesh& mesh, const Atlas& atlas) {
  AtlasMetrics am;
  std::vector<Vec3> pos;
  std::vector<Vec2> uv;
  std::vector<Face> faces;
  for (const ChartParam& cp : atlas.charts) {
    uint32_t base = static_cast<uint32_t>(pos.size());
    for (uint32_t v : cp.vertices) pos.push_back(mesh.positions[v]);
    uv.insert(uv.end(), cp.uv.begin(), cp.uv.end());
    for (const Face& f : cp.faces) faces.push_back({f[0] + base, f[1] + base, f[2] + base});
    am.boundary_overlaps += countBoundaryOverlaps(cp.uv, cp.faces);
    am.repairs += cp.repaired;
  }
  StretchMetrics sm = measureStretch(pos, uv, faces);
  am.l2 = sm.l2;
  am.linf = sm.linf;
  am.efficiency = sm.efficiency;
  am.flipped = sm.flipped;
  return am;
}

Status writeAtlasObj(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const std::string& path) {
  if (atlas.charts.size() != charts.charts.size())
    return makeError(ErrorCode::BadUsage, path + ": atlas and charts disagree on the chart count");
  // Shelf layout in chart order, a gap of 2% of the atlas side between charts.
  const size_t n = atlas.charts.size();
  std::vector<Vec2> lo(n), size(n), offset(n);
  double area = 0;
  for (size_t i = 0; i < n; ++i) {
    Vec2 l{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    Vec2 h{-l.x, -l.y};
    for (const Vec2& p : atlas.charts[i].uv) {
      l = {std::min(l.x, p.x), std::min(l.y, p.y)};
      h = {std::max(h.x, p.x), std::max(h.y, p.y)};
    }
    if (atlas.charts[i].uv.empty()) l = h = {0, 0};
    lo[i] = l;
    size[i] = h - l;
    area += size[i].x * size[i].y;
  }
  const double side = std::sqrt(std::max(area, 1e-300)), gap = 0.02 * side, row_width = 1.2 * side;
  double x = 0, y = 0, row_h = 0, width = 0;
  for (size_t i = 0; i < n; ++i) {
    if (x > 0 && x + size[i].x > row_width) {
      x = 0;
      y += row_h + gap;
      row_h = 0;
    }
    offset[i] = {x, y};
    x += size[i].x + gap;
    width = std::max(width, x);
    row_h = std::max(row_h, size[i].y);
  }
  const double extent = std::max({width, y + row_h, 1e-300});
  std::ofstream out(path);
  if (!out) return makeError(ErrorCode::Io, path + ": cannot write");
  out.precision(9);
  out << "# mcgim atlas: " << n << " charts, L2 stretch efficiency " << atlas.stretch_efficiency << "\n";
  for (const Vec3& p : mesh.positions) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (size_t i = 0; i < n; ++i)
    for (const Vec2& p : atlas.charts[i].uv) {
      Vec2 q = (p - lo[i] + offset[i]) * (1 / extent);
      out << "vt " << q.x << ' ' << q.y << '\n';
    }
  size_t base = 1;
  for (size_t i = 0; i < n; ++i) {
    const ChartParam& cp = atlas.charts[i];
    out << "g chart" << i << '\n';
    for (const Face& f : cp.faces) {
      out << 'f';
      for (int k = 0; k < 3; ++k) out << ' ' << cp.vertices[f[k]] + 1 << '/' << base + f[k];
      out << '\n';
    }
    base += cp.uv.size();
  }
  out.flush();
  if (!out) return makeError(ErrorCode::Io, path + ": cannot write");
  return okStatus();
}

}  // namespace mcgim
