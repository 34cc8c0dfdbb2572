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
//
// The stage's modules: param_local_chart.cpp (a chart as its own mesh), param_stretch.cpp (the stretch metric
// and energy), param_injectivity.cpp (the injectivity checks), param_start.cpp (the start maps),
// param_barrier.cpp (the boundary barrier), param_newton.cpp (the optimizer).
#include "parametrize.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <thread>

#include "parallel.h"
#include "param_detail.h"

namespace mcgim {
namespace {

// A chart of one triangle: its L2 optimum is the isometric map, but a corner sharper than this is a wedge
// thinner than a sample over a length that grows with the scale, and it pinches when sampled (§4.4) at every
// scale. Such a triangle is mapped to the equilateral triangle of its area instead: its stretch, and so its
// share of the samples under relative scaling, grows; the atlas's L2 hardly moves (it weighs by area).
constexpr double kMinLoneCornerDegrees = 20;

// The smallest corner angle of a triangle, in degrees (0 for a degenerate one).
double smallestAngleDegrees(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 p[3] = {a, b, c};
  double smallest = 180;
  for (int k = 0; k < 3; ++k) {
    const Vec3 u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
    const double lu = length(u), lv = length(v);
    if (!(lu > 0 && lv > 0)) return 0;
    smallest = std::min(smallest, std::acos(std::clamp(dot(u, v) / (lu * lv), -1.0, 1.0)) * 180 / std::numbers::pi);
  }
  return smallest;
}

// One chart's map (§4.2): its local mesh, a bijective start, the stretch optimization, and the start again
// when the optimized map is not injective; a lone sharp triangle, equilateral.
ChartParam parametrizeChart(const Mesh& mesh, const Chart& chart, const ParametrizeOptions& options) {
  ChartParam out;
  detail::LocalChart c = detail::makeLocalChart(mesh, chart);
  out.vertices = c.vertices;
  out.faces = c.faces;
  std::vector<detail::Frame> frames = detail::makeFrames(c);
  for (const detail::Frame& fr : frames) out.surface_area += fr.area;
  if (c.faces.size() == 1 && out.surface_area > 0) {
    const Face& t = c.faces[0];
    if (smallestAngleDegrees(c.positions[t[0]], c.positions[t[1]], c.positions[t[2]]) < kMinLoneCornerDegrees) {
      const double side = std::sqrt(4 * out.surface_area / std::sqrt(3.0));
      out.uv.assign(c.vertices.size(), Vec2{});
      out.uv[t[1]] = {side, 0};
      out.uv[t[2]] = {side / 2, side * std::sqrt(3.0) / 2};
      out.start_l2_stretch = measureStretch(c.positions, out.uv, c.faces).l2;
      return out;
    }
  }
  std::vector<double> x;
  if (!detail::startMap(c, frames, options.lscm_start, x, out.started_from_lscm)) {
    // No disk boundary or no embedding: keep whatever the last attempt gave; the flips are reported.
    if (x.size() != 2 * c.vertices.size()) x.assign(2 * c.vertices.size(), 0);
    out.uv = detail::toVec2(x);
    out.repaired = true;
    out.fell_back = true;
    return out;
  }
  const std::vector<double> start = x;
  out.start_l2_stretch = measureStretch(c.positions, detail::toVec2(start), c.faces).l2;
  const detail::NewtonStats stats = detail::minimizeStretch(c, frames, out.surface_area, options, x);
  out.iterations = stats.iterations;
  out.capped = stats.capped;
  if (!detail::injective(c, x)) {
    x = start;
    out.fell_back = true;
  }
  out.repaired = out.capped || out.fell_back;
  out.uv = detail::toVec2(x);
  return out;
}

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
  std::atomic<size_t> done{0};
  const std::thread::id caller = std::this_thread::get_id();
  parallelFor(todo, [&](size_t i) {
    atlas.charts[order[i]] = parametrizeChart(mesh, charts.charts[order[i]], options);
    const size_t d = done.fetch_add(1) + 1;
    if (std::this_thread::get_id() == caller)  // Progress is not thread-safe: only the caller reports
      progress.update(static_cast<double>(d) / static_cast<double>(std::max<size_t>(1, todo)));
  });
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

}  // namespace mcgim
