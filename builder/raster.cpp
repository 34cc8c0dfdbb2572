// §4.4 per-chart rasterization (Sander, Wood, Gortler, Snyder, Hoppe 2003, "Multi-chart geometry images"):
// interior scan conversion, boundary rasterization and non-manifold dilation of one chart on its own grid.
// Shared by packing (§4.3: a chart's footprint is its defined samples) and sampling.
#include <algorithm>
#include <bit>
#include <numbers>

#include "sample.h"
#include "union_find.h"

namespace mcgim {
namespace {

// Samples kept around the chart's uv bounding box before trimming: 0.5 for the boundary band, the rest for
// dilation, which adds at most one ring per pass around samples that are already defined.
constexpr int kMargin = 6;
// Lattice points this far (in samples) outside a triangle edge still count as inside, so a point on an edge
// shared by two triangles is never missed by rounding; the first triangle in chart order takes it.
constexpr double kInsideTolerance = 1e-9;
// §4.4 boundary rasterization: half the width of the rectangle centred on each boundary edge.
constexpr double kBandHalfWidth = 0.5;
constexpr int kMaxDilationPasses = 64;
constexpr int kMaxFillRounds = 4;
// Hole filling: an enclosed undefined sample this close (in samples) to the chart boundary lies in a notch
// the boundary band closed (the band reaches 0.5, so a notch sample sits between 0.5 and about 1).
constexpr double kNotchDistance = 1.0;  // hole filling and dilation alternate until neither changes anything
constexpr uint32_t kNoFace = 0xFFFFFFFFu;

// The 4 grid neighbours G_k and the 4 diagonal neighbours D_k of a sample, counter-clockwise; quad k lies
// between G_k and G_{k+1} and has D_k as its far corner.
constexpr int kGx[4] = {1, 0, -1, 0}, kGy[4] = {0, 1, 0, -1};
constexpr int kDx[4] = {1, -1, -1, 1}, kDy[4] = {1, 1, -1, -1};

struct Fan {
  int triangles = 0;  // quads around the sample that hold a triangle containing it
  int linked = 0;     // grid edges from the sample shared by two of those triangles
  int dangling = 0;   // defined neighbours it shares no triangle with: a grid edge with no triangle on either
                      // side, or a diagonal neighbour whose quad has only the two of them
};

// §3 rule on the defined mask: a quad with 3 or 4 defined corners holds triangles covering every defined
// corner; the triangle around a corner contains the grid edge to a neighbour iff that neighbour is defined.
template <class Defined>
Fan fanAt(const Defined& defined, int i, int j) {
  bool g[4], d[4], tri[4];
  for (int k = 0; k < 4; ++k) {
    g[k] = defined(i + kGx[k], j + kGy[k]);
    d[k] = defined(i + kDx[k], j + kDy[k]);
  }
  Fan fan;
  for (int k = 0; k < 4; ++k) {
    tri[k] = int(g[k]) + int(d[k]) + int(g[(k + 1) % 4]) >= 2;
    fan.triangles += tri[k];
  }
  for (int k = 0; k < 4; ++k) {
    fan.linked += tri[(k + 3) % 4] && tri[k] && g[k];
    fan.dangling += g[k] && !tri[(k + 3) % 4] && !tri[k];
    fan.dangling += d[k] && !g[k] && !g[(k + 1) % 4];
  }
  return fan;
}

// One fan (open or closed) of at least one triangle.
bool isManifold(Fan fan) { return fan.triangles >= 1 && fan.triangles - fan.linked <= 1; }
// Manifold, and connected in the reconstruction to every neighbour rasterization made it adjacent to, so
// dilation never splits a chart that boundary rasterization connected.
bool isSettled(Fan fan) { return isManifold(fan) && fan.dangling == 0; }

struct Grid {
  int width = 0, height = 0;
  std::vector<SampleKind> kind;
  std::vector<uint8_t> forbidden;  // opened mouths (see openHole): dilation may not define these
  std::vector<Vec3> position;
  std::vector<uint32_t> face;
  size_t index(int i, int j) const { return size_t(j) * size_t(width) + size_t(i); }
  bool defined(int i, int j) const {
    return i >= 0 && j >= 0 && i < width && j < height && kind[index(i, j)] != SampleKind::Undefined;
  }
  bool settledAt(int i, int j) const {
    return isSettled(fanAt([this](int x, int y) { return defined(x, y); }, i, j));
  }
};

void interiorRasterize(Grid& grid, int ox, int oy, const std::vector<Vec2>& q, const std::vector<Vec3>& p,
                       const ChartParam& param, const Chart& chart) {
  for (size_t fi = 0; fi < param.faces.size(); ++fi) {
    const Face& f = param.faces[fi];
    Vec2 a = q[f[0]], b = q[f[1]], c = q[f[2]];
    double area = cross(b - a, c - a);
    if (!(std::abs(area) > 0)) continue;  // zero-area in uv: the boundary band or a neighbour covers it
    double s = area > 0 ? 1.0 : -1.0;
    Vec2 v[3] = {a, b, c};
    double tol[3];
    for (int k = 0; k < 3; ++k) {
      Vec2 e = v[(k + 1) % 3] - v[k];
      tol[k] = kInsideTolerance * std::sqrt(dot(e, e));
    }
    double lo_x = std::min({a.x, b.x, c.x}), hi_x = std::max({a.x, b.x, c.x});
    double lo_y = std::min({a.y, b.y, c.y}), hi_y = std::max({a.y, b.y, c.y});
    int i0 = std::max(0, int(std::ceil(lo_x - 1e-6)) - ox), i1 = std::min(grid.width - 1, int(std::floor(hi_x + 1e-6)) - ox);
    int j0 = std::max(0, int(std::ceil(lo_y - 1e-6)) - oy), j1 = std::min(grid.height - 1, int(std::floor(hi_y + 1e-6)) - oy);
    uint32_t mesh_face = fi < chart.faces.size() ? chart.faces[fi] : kNoFace;
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        size_t idx = grid.index(i, j);
        if (grid.kind[idx] != SampleKind::Undefined) continue;
        Vec2 x{double(i + ox), double(j + oy)};
        // w[k]: s × twice the signed area opposite vertex k+2 (edge v[k] -> v[k+1]).
        double w[3];
        bool inside = true;
        for (int k = 0; k < 3 && inside; ++k) {
          w[k] = s * cross(v[(k + 1) % 3] - v[k], x - v[k]);
          inside = w[k] >= -tol[k];
        }
        if (!inside) continue;
        // Barycentric coordinates: vertex k is opposite edge k+1.
        double l0 = std::max(0.0, w[1]), l1 = std::max(0.0, w[2]), l2 = std::max(0.0, w[0]);
        double sum = l0 + l1 + l2;
        if (!(sum > 0)) continue;
        grid.kind[idx] = SampleKind::Interior;
        grid.position[idx] = (p[f[0]] * l0 + p[f[1]] * l1 + p[f[2]] * l2) / sum;
        grid.face[idx] = mesh_face;
      }
    }
  }
}

// Directed uv edges of the chart's faces with no reverse edge, in ascending (from, to) order. Linear in the
// faces: out-edges bucketed by their first vertex (each bucket sorted), the reverse looked up in its bucket.
std::vector<std::pair<uint32_t, uint32_t>> boundaryEdges(const ChartParam& param) {
  const size_t nv = param.uv.size();
  std::vector<uint32_t> start(nv + 1, 0), to(param.faces.size() * 3);
  for (const Face& f : param.faces)
    for (int k = 0; k < 3; ++k) ++start[f[k] + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (const Face& f : param.faces)
    for (int k = 0; k < 3; ++k) to[fill[f[k]]++] = f[(k + 1) % 3];
  for (size_t v = 0; v < nv; ++v) std::sort(to.begin() + start[v], to.begin() + start[v + 1]);
  auto has = [&](uint32_t a, uint32_t b) {
    return std::binary_search(to.begin() + start[a], to.begin() + start[a + 1], b);
  };
  std::vector<std::pair<uint32_t, uint32_t>> out;
  for (uint32_t a = 0; a < nv; ++a)
    for (uint32_t e = start[a]; e < start[a + 1]; ++e)
      if (!has(to[e], a)) out.emplace_back(a, to[e]);
  return out;
}

// §4.4 boundary rasterization: undefined samples within half a sample of a boundary edge get the closest
// boundary point; among several edges the closest wins (the first in edge order on a tie).
void boundaryRasterize(Grid& grid, int ox, int oy, const std::vector<Vec2>& q, const std::vector<Vec3>& p,
                       const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  std::vector<double> best(grid.kind.size(), std::numeric_limits<double>::infinity());
  for (auto [ua, ub] : edges) {
    Vec2 a = q[ua], b = q[ub], e = b - a;
    double len2 = dot(e, e);
    int i0 = std::max(0, int(std::ceil(std::min(a.x, b.x) - kBandHalfWidth)) - ox);
    int i1 = std::min(grid.width - 1, int(std::floor(std::max(a.x, b.x) + kBandHalfWidth)) - ox);
    int j0 = std::max(0, int(std::ceil(std::min(a.y, b.y) - kBandHalfWidth)) - oy);
    int j1 = std::min(grid.height - 1, int(std::floor(std::max(a.y, b.y) + kBandHalfWidth)) - oy);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        size_t idx = grid.index(i, j);
        SampleKind k = grid.kind[idx];
        if (k == SampleKind::Interior) continue;
        Vec2 x{double(i + ox), double(j + oy)};
        double t = len2 > 0 ? std::clamp(dot(x - a, e) / len2, 0.0, 1.0) : 0.0;
        Vec2 c = a + e * t, dx = x - c;
        double dist = std::sqrt(dot(dx, dx));
        if (dist > kBandHalfWidth || !(dist < best[idx])) continue;
        best[idx] = dist;
        grid.kind[idx] = SampleKind::Boundary;
        grid.position[idx] = p[ua] + (p[ub] - p[ua]) * t;
        grid.face[idx] = kNoFace;
      }
    }
  }
}

// Opens a large hole (see fillHoles) at its mouth: the fewest band or dilated samples (never interior ones)
// whose removal joins the hole to the outside through 8-connected undefined samples, found breadth-first
// (ties: lowest sample index first). They become undefined and forbidden to dilation. Returns false when
// interior samples close the mouth: the chart is undersampled there and stays an annulus.
bool openHole(Grid& grid, const std::vector<uint32_t>& hole, const std::vector<uint8_t>& outside) {
  std::vector<uint32_t> from(grid.kind.size(), kNoFace);
  std::vector<uint32_t> frontier = hole, next;
  for (uint32_t h : hole) from[h] = h;
  uint32_t reached = kNoFace, via = kNoFace;
  while (!frontier.empty() && reached == kNoFace) {
    next.clear();
    for (uint32_t idx : frontier) {
      int i = int(idx % uint32_t(grid.width)), j = int(idx / uint32_t(grid.width));
      for (int dj = -1; dj <= 1 && reached == kNoFace; ++dj)
        for (int di = -1; di <= 1 && reached == kNoFace; ++di) {
          int x = i + di, y = j + dj;
          if (x < 0 || y < 0 || x >= grid.width || y >= grid.height) continue;
          uint32_t n = uint32_t(grid.index(x, y));
          if (from[n] != kNoFace) continue;
          if (outside[n]) {
            reached = n;
            via = idx;
            break;
          }
          SampleKind k = grid.kind[n];
          if (k != SampleKind::Boundary && k != SampleKind::Dilated) continue;
          from[n] = idx;
          next.push_back(n);
        }
      if (reached != kNoFace) break;
    }
    std::sort(next.begin(), next.end());
    frontier.swap(next);
  }
  if (reached == kNoFace) return false;
  for (uint32_t at = via; grid.kind[at] != SampleKind::Undefined; at = from[at]) {
    grid.kind[at] = SampleKind::Undefined;
    grid.forbidden[at] = 1;
  }
  return true;
}

// Holes: undefined samples that no 8-connected path of undefined samples joins to the grid border. (Two
// undefined samples diagonal in a quad are joined: such a quad holds no triangle.) A hole appears where the
// boundary band closes a notch of the chart narrower than a sample; it is filled like the band, with the
// closest boundary point, so the discrete chart stays a disk. Returns whether anything was filled.
bool fillHoles(Grid& grid, int ox, int oy, const std::vector<Vec2>& q, const std::vector<Vec3>& p,
               const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  std::vector<uint8_t> outside(grid.kind.size(), 0);
  std::vector<uint32_t> stack;
  auto push = [&](int i, int j) {
    if (i < 0 || j < 0 || i >= grid.width || j >= grid.height) return;
    size_t idx = grid.index(i, j);
    if (outside[idx] || grid.kind[idx] != SampleKind::Undefined) return;
    outside[idx] = 1;
    stack.push_back(uint32_t(idx));
  };
  for (int i = 0; i < grid.width; ++i) {
    push(i, 0);
    push(i, grid.height - 1);
  }
  for (int j = 0; j < grid.height; ++j) {
    push(0, j);
    push(grid.width - 1, j);
  }
  while (!stack.empty()) {
    uint32_t idx = stack.back();
    stack.pop_back();
    int i = int(idx % uint32_t(grid.width)), j = int(idx / uint32_t(grid.width));
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) push(i + di, j + dj);
  }
  // Enclosed components (8-connected), each filled only if every sample is a notch sample: within
  // kNotchDistance of the chart boundary. A larger enclosed region is uv the chart surrounds but does not
  // cover (other charts, a mesh hole) closed off at a mouth narrower than a sample: filling it would cover
  // that surface, so it is opened at its mouth instead (openHole), or, where interior samples close the
  // mouth, left as a hole, and the raster is not a disk.
  bool filled = false;
  std::vector<uint8_t> seen(grid.kind.size(), 0);
  std::vector<uint32_t> component;
  std::vector<Vec3> fill_position;
  for (size_t start = 0; start < grid.kind.size(); ++start) {
    if (outside[start] || seen[start] || grid.kind[start] != SampleKind::Undefined) continue;
    component.clear();
    stack.assign(1, uint32_t(start));
    seen[start] = 1;
    while (!stack.empty()) {
      uint32_t idx = stack.back();
      stack.pop_back();
      component.push_back(idx);
      int i = int(idx % uint32_t(grid.width)), j = int(idx / uint32_t(grid.width));
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          int x = i + di, y = j + dj;
          if (x < 0 || y < 0 || x >= grid.width || y >= grid.height) continue;
          size_t n = grid.index(x, y);
          if (seen[n] || grid.kind[n] != SampleKind::Undefined) continue;
          seen[n] = 1;
          stack.push_back(uint32_t(n));
        }
    }
    std::sort(component.begin(), component.end());
    fill_position.assign(component.size(), Vec3{});
    bool notch = true;
    for (size_t k = 0; k < component.size() && notch; ++k) {
      int i = int(component[k] % uint32_t(grid.width)), j = int(component[k] / uint32_t(grid.width));
      Vec2 x{double(i + ox), double(j + oy)};
      double best = std::numeric_limits<double>::infinity();
      for (auto [ua, ub] : edges) {
        Vec2 a = q[ua], e = q[ub] - a;
        double len2 = dot(e, e);
        double t = len2 > 0 ? std::clamp(dot(x - a, e) / len2, 0.0, 1.0) : 0.0;
        Vec2 d = x - (a + e * t);
        if (double dist = dot(d, d); dist < best) {
          best = dist;
          fill_position[k] = p[ua] + (p[ub] - p[ua]) * t;
        }
      }
      notch = best <= kNotchDistance * kNotchDistance;
    }
    if (!notch) {
      filled = openHole(grid, component, outside) || filled;
      continue;
    }
    for (size_t k = 0; k < component.size(); ++k) {
      grid.kind[component[k]] = SampleKind::Boundary;
      grid.position[component[k]] = fill_position[k];
      grid.face[component[k]] = kNoFace;
    }
    filled = true;
  }
  return filled;
}

// Unsettled samples within `r` of (i, j).
int unsettledNear(const Grid& grid, int i, int j, int r) {
  int n = 0;
  for (int y = j - r; y <= j + r; ++y)
    for (int x = i - r; x <= i + r; ++x)
      if (grid.defined(x, y) && !grid.settledAt(x, y)) ++n;
  return n;
}

// §4.4 non-manifold dilation: each unsettled sample p (non-manifold, or sharing no triangle with a defined
// neighbour) gets the fewest undefined neighbours (copies of p) that settle it; among equally small sets, the
// one leaving the fewest unsettled samples nearby, then the first in neighbour order. Repeated until no
// sample changes.
void dilate(Grid& grid) {
  for (int pass = 0; pass < kMaxDilationPasses; ++pass) {
    bool changed = false;
    for (int j = 0; j < grid.height; ++j) {
      for (int i = 0; i < grid.width; ++i) {
        if (!grid.defined(i, j) || grid.settledAt(i, j)) continue;
        int cand_x[8], cand_y[8], n = 0;
        for (int k = 0; k < 4; ++k) {
          int xs[2] = {i + kGx[k], i + kDx[k]}, ys[2] = {j + kGy[k], j + kDy[k]};
          for (int t = 0; t < 2; ++t) {
            int x = xs[t], y = ys[t];
            if (x < 0 || y < 0 || x >= grid.width || y >= grid.height || grid.defined(x, y)) continue;
            if (grid.forbidden[grid.index(x, y)]) continue;
            cand_x[n] = x;
            cand_y[n] = y;
            ++n;
          }
        }
        unsigned best_mask = 0;
        int best_score = std::numeric_limits<int>::max();
        for (int size = 1; size <= n && best_mask == 0; ++size) {
          for (unsigned mask = 1; mask < (1u << n); ++mask) {
            if (std::popcount(mask) != size) continue;
            for (int c = 0; c < n; ++c)
              if (mask >> c & 1) grid.kind[grid.index(cand_x[c], cand_y[c])] = SampleKind::Dilated;
            if (grid.settledAt(i, j)) {
              int score = unsettledNear(grid, i, j, 2);
              if (score < best_score) {
                best_score = score;
                best_mask = mask;
              }
            }
            for (int c = 0; c < n; ++c)
              if (mask >> c & 1) grid.kind[grid.index(cand_x[c], cand_y[c])] = SampleKind::Undefined;
          }
        }
        if (best_mask == 0) continue;
        Vec3 pos = grid.position[grid.index(i, j)];
        for (int c = 0; c < n; ++c) {
          if (!(best_mask >> c & 1)) continue;
          size_t idx = grid.index(cand_x[c], cand_y[c]);
          grid.kind[idx] = SampleKind::Dilated;
          grid.position[idx] = pos;
          grid.face[idx] = kNoFace;
        }
        changed = true;
      }
    }
    if (!changed) break;
  }
}

}  // namespace

Transform2D chartTransform(double scale, int orientation, int orientations) {
  int n = std::max(1, orientations);
  int k = ((orientation % n) + n) % n;
  double c, s;
  if ((4 * k) % n == 0) {  // quarter turns exactly, so axis-aligned layouts stay exact
    static constexpr double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
    c = kCos[(4 * k) / n];
    s = kSin[(4 * k) / n];
  } else {
    double angle = 2.0 * std::numbers::pi * double(k) / double(n);
    c = std::cos(angle);
    s = std::sin(angle);
  }
  Transform2D t;
  t.m00 = scale * c;
  t.m01 = -scale * s;
  t.m10 = scale * s;
  t.m11 = scale * c;
  return t;
}

ChartRaster rasterizeChart(const Mesh& mesh, const Chart& chart, const ChartParam& param, double scale,
                           int orientation, int orientations) {
  ChartRaster out;
  if (param.faces.empty() || param.uv.empty() || !(scale > 0)) return out;
  Transform2D transform = chartTransform(scale, orientation, orientations);
  std::vector<Vec2> q(param.uv.size());
  std::vector<Vec3> p(param.uv.size());
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  for (size_t v = 0; v < param.uv.size(); ++v) {
    q[v] = transform.apply(param.uv[v]);
    p[v] = v < param.vertices.size() && param.vertices[v] < mesh.positions.size() ? mesh.positions[param.vertices[v]]
                                                                                   : Vec3{};
    lo_x = std::min(lo_x, q[v].x);
    lo_y = std::min(lo_y, q[v].y);
    hi_x = std::max(hi_x, q[v].x);
    hi_y = std::max(hi_y, q[v].y);
  }
  if (!std::isfinite(lo_x) || !std::isfinite(lo_y) || !std::isfinite(hi_x) || !std::isfinite(hi_y)) return out;
  int ox = int(std::floor(lo_x)) - kMargin, oy = int(std::floor(lo_y)) - kMargin;
  Grid grid;
  grid.width = int(std::floor(hi_x)) + kMargin - ox + 1;
  grid.height = int(std::floor(hi_y)) + kMargin - oy + 1;
  grid.kind.assign(size_t(grid.width) * size_t(grid.height), SampleKind::Undefined);
  grid.position.assign(grid.kind.size(), Vec3{});
  grid.face.assign(grid.kind.size(), kNoFace);
  grid.forbidden.assign(grid.kind.size(), 0);

  std::vector<std::pair<uint32_t, uint32_t>> edges = boundaryEdges(param);
  interiorRasterize(grid, ox, oy, q, p, param, chart);
  boundaryRasterize(grid, ox, oy, q, p, edges);
  dilate(grid);
  for (int round = 0; round < kMaxFillRounds && fillHoles(grid, ox, oy, q, p, edges); ++round) dilate(grid);

  int i0 = grid.width, i1 = -1, j0 = grid.height, j1 = -1;
  for (int j = 0; j < grid.height; ++j)
    for (int i = 0; i < grid.width; ++i)
      if (grid.defined(i, j)) {
        i0 = std::min(i0, i);
        i1 = std::max(i1, i);
        j0 = std::min(j0, j);
        j1 = std::max(j1, j);
      }
  if (i1 < 0) return out;
  out.width = i1 - i0 + 1;
  out.height = j1 - j0 + 1;
  out.origin_x = ox + i0;
  out.origin_y = oy + j0;
  size_t n = size_t(out.width) * size_t(out.height);
  out.kind.assign(n, SampleKind::Undefined);
  out.position.assign(n, Vec3{});
  out.face.assign(n, kNoFace);
  for (int j = 0; j < out.height; ++j) {
    for (int i = 0; i < out.width; ++i) {
      size_t src = grid.index(i + i0, j + j0), dst = size_t(j) * size_t(out.width) + size_t(i);
      out.kind[dst] = grid.kind[src];
      out.position[dst] = grid.position[src];
      out.face[dst] = grid.face[src];
      switch (grid.kind[src]) {
        case SampleKind::Interior: ++out.interior; break;
        case SampleKind::Boundary: ++out.boundary; break;
        case SampleKind::Dilated: ++out.dilated; break;
        default: break;
      }
    }
  }
  out.defined = out.interior + out.boundary + out.dilated;
  out.disk = measureRaster(out).disk;
  return out;
}

RasterTopology measureRaster(const ChartRaster& raster) {
  RasterTopology topo;
  int w = raster.width, h = raster.height;
  auto defined = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < w && j < h && raster.kind[size_t(j) * size_t(w) + size_t(i)] != SampleKind::Undefined;
  };
  auto quadCount = [&](int i, int j) {  // defined corners of the quad with lower-left corner (i, j)
    return int(defined(i, j)) + int(defined(i + 1, j)) + int(defined(i + 1, j + 1)) + int(defined(i, j + 1));
  };
  UnionFind uf(size_t(w) * size_t(h));
  for (int j = -1; j < h; ++j) {
    for (int i = -1; i < w; ++i) {
      int c = quadCount(i, j);
      if (c == 4) topo.triangles += 2;
      if (c == 3) topo.triangles += 1;
      if (c >= 3) ++topo.edges;  // the quad's diagonal (interior when 4, a boundary edge when 3)
    }
  }
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (!defined(i, j)) continue;
      ++topo.vertices;
      if (!isManifold(fanAt(defined, i, j))) ++topo.nonmanifold_samples;
      size_t idx = size_t(j) * size_t(w) + size_t(i);
      // Grid edge to the right: in the quads below (i, j-1) and above (i, j).
      if (defined(i + 1, j) && (quadCount(i, j - 1) >= 3 || quadCount(i, j) >= 3)) {
        ++topo.edges;
        uf.unite(uint32_t(idx), uint32_t(idx + 1));
      }
      // Grid edge upwards: in the quads left (i-1, j) and right (i, j).
      if (defined(i, j + 1) && (quadCount(i - 1, j) >= 3 || quadCount(i, j) >= 3)) {
        ++topo.edges;
        uf.unite(uint32_t(idx), uint32_t(idx + size_t(w)));
      }
    }
  }
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      size_t idx = size_t(j) * size_t(w) + size_t(i);
      if (defined(i, j) && uf.find(uint32_t(idx)) == idx) ++topo.components;
    }
  topo.euler = long(topo.vertices) - long(topo.edges) + long(topo.triangles);
  topo.disk = topo.vertices > 0 && topo.components == 1 && topo.nonmanifold_samples == 0 && topo.euler == 1;
  return topo;
}

}  // namespace mcgim
