// §4.4 per-chart rasterization (Sander, Wood, Gortler, Snyder, Hoppe 2003, "Multi-chart geometry images"):
// interior scan conversion, boundary rasterization and non-manifold dilation of one chart on its own grid.
// Shared by packing (§4.3: a chart's footprint is its defined samples) and sampling.
#include "raster.h"

#include <algorithm>
#include <bit>
#include <numbers>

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
// Hole filling and dilation alternate: dilation next to an opened slit can close off part of the hole again
// (horse at 256K), and each round opens what is left; 4 rounds were too few there, 12 were enough.
constexpr int kMaxFillRounds = 12;
// Hole filling: an enclosed undefined sample this close (in samples) to the chart boundary lies in a notch
// the boundary band closed (the band reaches 0.5, so a notch sample sits between 0.5 and about 1).
constexpr double kNotchDistance = 1.0;
// Hole opening: an interior sample this close (in samples) to the chart boundary may be removed to open a
// slit (two parts of the uv boundary within a sample of each other); it costs as much as this many band
// samples, so the opening runs through band samples where it can.
constexpr float kMouthDistance = 1.0f;
constexpr float kInteriorMouthCost = 2.0f;
// Two boundary points this far apart along the boundary (in samples) but within a sample or two in uv are
// the two sides of a slit (three samples: farther than any two points of one side a sample apart).
constexpr double kSlitArc = 3.0;
// Reach of the closest-boundary field (nearBoundary): the larger of the two distances above.
constexpr double kNearDistance = 1.0;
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
  // The boundary edge (index into chartBoundaryEdges) whose point a band or filled sample holds; a dilated
  // sample's source's; kNoFace for interior samples (hole opening).
  std::vector<uint32_t> anchor;
  std::vector<float> near_dist;  // nearBoundary, computed when the first hole is found
  std::vector<Vec3> near_position;
  std::vector<uint32_t> near_edge;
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
    double lo_x = std::min({a.x, b.x, c.x}), hi_x = std::max({a.x, b.x, c.x});
    double lo_y = std::min({a.y, b.y, c.y}), hi_y = std::max({a.y, b.y, c.y});
    int i0 = std::max(0, int(std::ceil(lo_x - 1e-6)) - ox),
        i1 = std::min(grid.width - 1, int(std::floor(hi_x + 1e-6)) - ox);
    int j0 = std::max(0, int(std::ceil(lo_y - 1e-6)) - oy),
        j1 = std::min(grid.height - 1, int(std::floor(hi_y + 1e-6)) - oy);
    if (i0 > i1 || j0 > j1) continue;  // no sample centre in its box (most faces at coarse scales)
    double s = area > 0 ? 1.0 : -1.0;
    Vec2 v[3] = {a, b, c};
    double tol[3];
    for (int k = 0; k < 3; ++k) {
      Vec2 e = v[(k + 1) % 3] - v[k];
      tol[k] = kInsideTolerance * std::sqrt(dot(e, e));
    }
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

}  // namespace

// Linear in the faces: out-edges bucketed by their first vertex (each bucket sorted), the reverse looked up in
// its bucket.
UvEdges chartBoundaryEdges(const ChartParam& param) {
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
  UvEdges out;
  for (uint32_t a = 0; a < nv; ++a)
    for (uint32_t e = start[a]; e < start[a + 1]; ++e)
      if (!has(to[e], a)) out.emplace_back(a, to[e]);
  return out;
}

namespace {

// §4.4 boundary rasterization: undefined samples within half a sample of a boundary edge get the closest
// boundary point; among several edges the closest wins (the first in edge order on a tie).
void boundaryRasterize(Grid& grid, int ox, int oy, const std::vector<Vec2>& q, const std::vector<Vec3>& p,
                       const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  std::vector<double> best(grid.kind.size(), std::numeric_limits<double>::infinity());
  for (uint32_t edge = 0; edge < edges.size(); ++edge) {
    auto [ua, ub] = edges[edge];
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
        grid.anchor[idx] = edge;
        grid.face[idx] = kNoFace;
      }
    }
  }
}

// The closest boundary point of every sample within kNearDistance of a boundary edge (hole filling and
// opening read it): near_dist is the distance in samples (infinity farther away), near_position the surface
// point; among several edges the first in edge order wins a tie.
void nearBoundary(Grid& grid, int ox, int oy, const std::vector<Vec2>& q, const std::vector<Vec3>& p,
                  const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  grid.near_dist.assign(grid.kind.size(), std::numeric_limits<float>::infinity());
  grid.near_position.assign(grid.kind.size(), Vec3{});
  grid.near_edge.assign(grid.kind.size(), kNoFace);
  for (uint32_t edge = 0; edge < edges.size(); ++edge) {
    auto [ua, ub] = edges[edge];
    Vec2 a = q[ua], b = q[ub], e = b - a;
    double len2 = dot(e, e);
    int i0 = std::max(0, int(std::ceil(std::min(a.x, b.x) - kNearDistance)) - ox);
    int i1 = std::min(grid.width - 1, int(std::floor(std::max(a.x, b.x) + kNearDistance)) - ox);
    int j0 = std::max(0, int(std::ceil(std::min(a.y, b.y) - kNearDistance)) - oy);
    int j1 = std::min(grid.height - 1, int(std::floor(std::max(a.y, b.y) + kNearDistance)) - oy);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        size_t idx = grid.index(i, j);
        Vec2 x{double(i + ox), double(j + oy)};
        double t = len2 > 0 ? std::clamp(dot(x - a, e) / len2, 0.0, 1.0) : 0.0;
        Vec2 d = x - (a + e * t);
        double dist = std::sqrt(dot(d, d));
        if (dist > kNearDistance || !(dist < double(grid.near_dist[idx]))) continue;
        grid.near_dist[idx] = float(dist);
        grid.near_position[idx] = p[ua] + (p[ub] - p[ua]) * t;
        grid.near_edge[idx] = edge;
      }
    }
  }
}

// Arc-length position (in samples) of each boundary edge's start along its boundary loop, and the loop's
// length, so hole opening can tell the two sides of a slit (near in uv, far along the boundary).
struct BoundaryArcs {
  std::vector<double> position, loop_length;  // per edge
  std::vector<uint32_t> loop;                 // per edge
};
BoundaryArcs boundaryArcs(const std::vector<Vec2>& q, const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  BoundaryArcs arcs;
  size_t n = edges.size();
  arcs.position.assign(n, 0);
  arcs.loop_length.assign(n, 0);
  arcs.loop.assign(n, kNoFace);
  // edges are sorted by their first vertex: the edge leaving vertex v is found by binary search.
  auto leaving = [&](uint32_t v) {
    auto it = std::lower_bound(edges.begin(), edges.end(), std::make_pair(v, uint32_t(0)));
    return it != edges.end() && it->first == v ? uint32_t(it - edges.begin()) : kNoFace;
  };
  std::vector<uint32_t> members;
  for (uint32_t first = 0; first < n; ++first) {
    if (arcs.loop[first] != kNoFace) continue;
    members.clear();
    double at = 0;
    for (uint32_t e = first; e != kNoFace && arcs.loop[e] == kNoFace; e = leaving(edges[e].second)) {
      arcs.loop[e] = first;
      arcs.position[e] = at;
      Vec2 d = q[edges[e].second] - q[edges[e].first];
      at += std::sqrt(dot(d, d));
      members.push_back(e);
    }
    for (uint32_t e : members) arcs.loop_length[e] = at;
  }
  return arcs;
}

// Distance along the boundary between two edges' starts (infinity on different loops or unknown edges).
double arcDistance(const BoundaryArcs& arcs, uint32_t a, uint32_t b) {
  if (a == kNoFace || b == kNoFace || arcs.loop[a] != arcs.loop[b]) return std::numeric_limits<double>::infinity();
  double d = std::abs(arcs.position[a] - arcs.position[b]);
  return std::min(d, arcs.loop_length[a] - d);
}

// The chart's boundary edges bucketed by the raster cells their uv bounding boxes cover (hole opening).
struct EdgeBuckets {
  int width = 0, height = 0, ox = 0, oy = 0;
  std::vector<uint32_t> start, edge;  // cell c holds edge[start[c] .. start[c+1])
};
EdgeBuckets bucketEdges(const Grid& grid, int ox, int oy, const std::vector<Vec2>& q,
                        const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  EdgeBuckets b;
  b.width = grid.width;
  b.height = grid.height;
  b.ox = ox;
  b.oy = oy;
  b.start.assign(size_t(b.width) * size_t(b.height) + 1, 0);
  auto cells = [&](size_t e, auto&& visit) {
    Vec2 p0 = q[edges[e].first], p1 = q[edges[e].second];
    int i0 = std::max(0, int(std::floor(std::min(p0.x, p1.x))) - ox);
    int i1 = std::min(b.width - 1, int(std::floor(std::max(p0.x, p1.x))) - ox);
    int j0 = std::max(0, int(std::floor(std::min(p0.y, p1.y))) - oy);
    int j1 = std::min(b.height - 1, int(std::floor(std::max(p0.y, p1.y))) - oy);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) visit(size_t(j) * size_t(b.width) + size_t(i));
  };
  for (size_t e = 0; e < edges.size(); ++e) cells(e, [&](size_t c) { ++b.start[c + 1]; });
  for (size_t c = 0; c + 1 < b.start.size(); ++c) b.start[c + 1] += b.start[c];
  b.edge.resize(b.start.back());
  std::vector<uint32_t> fill(b.start.begin(), b.start.end() - 1);
  for (size_t e = 0; e < edges.size(); ++e) cells(e, [&](size_t c) { b.edge[fill[c]++] = uint32_t(e); });
  return b;
}

// Whether the uv segment s0 -> s1 properly crosses a boundary edge (touching at an end does not count).
bool crossesBoundary(const EdgeBuckets& b, const std::vector<Vec2>& q,
                     const std::vector<std::pair<uint32_t, uint32_t>>& edges, Vec2 s0, Vec2 s1) {
  int i0 = std::max(0, int(std::floor(std::min(s0.x, s1.x))) - b.ox);
  int i1 = std::min(b.width - 1, int(std::floor(std::max(s0.x, s1.x))) - b.ox);
  int j0 = std::max(0, int(std::floor(std::min(s0.y, s1.y))) - b.oy);
  int j1 = std::min(b.height - 1, int(std::floor(std::max(s0.y, s1.y))) - b.oy);
  Vec2 d = s1 - s0;
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      size_t c = size_t(j) * size_t(b.width) + size_t(i);
      for (uint32_t k = b.start[c]; k < b.start[c + 1]; ++k) {
        Vec2 a = q[edges[b.edge[k]].first], e = q[edges[b.edge[k]].second] - a;
        double d0 = cross(e, s0 - a), d1 = cross(e, s1 - a);
        double d2 = cross(d, a - s0), d3 = cross(d, a + e - s0);
        if (((d0 < 0 && d1 > 0) || (d0 > 0 && d1 < 0)) && ((d2 < 0 && d3 > 0) || (d2 > 0 && d3 < 0))) return true;
      }
    }
  return false;
}

// Closest point of edge `edge` to x.
Vec2 closestOnEdge(const std::vector<Vec2>& q, const std::vector<std::pair<uint32_t, uint32_t>>& edges, uint32_t edge,
                   Vec2 x) {
  Vec2 a = q[edges[edge].first], e = q[edges[edge].second] - a;
  double len2 = dot(e, e);
  return a + e * (len2 > 0 ? std::clamp(dot(x - a, e) / len2, 0.0, 1.0) : 0.0);
}

// An interior sample torn across a slit: it lies near one part of the boundary, and a defined neighbour
// stands for a point of (band, filled, dilated: Grid::anchor) or lies near (interior: Grid::near_edge) a part
// more than kSlitArc samples away along the boundary, with uv the chart does not cover between the two (the
// segment from the sample to that point crosses the boundary). In the reconstruction the two would share a
// triangle spanning that uv. (Both sides of a strip a few samples wide are far apart along the boundary too,
// but the chart covers the uv between them.)
bool tornAcrossSlit(const Grid& grid, const BoundaryArcs& arcs, const EdgeBuckets& buckets, const std::vector<Vec2>& q,
                    const std::vector<std::pair<uint32_t, uint32_t>>& edges, uint32_t idx) {
  uint32_t own = grid.near_edge[idx];
  if (own == kNoFace) return false;
  int i = int(idx % uint32_t(grid.width)), j = int(idx / uint32_t(grid.width));
  for (int dj = -1; dj <= 1; ++dj)
    for (int di = -1; di <= 1; ++di) {
      if (!(di || dj) || !grid.defined(i + di, j + dj)) continue;
      size_t t = grid.index(i + di, j + dj);
      bool interior = grid.kind[t] == SampleKind::Interior;
      uint32_t other = interior ? grid.near_edge[t] : grid.anchor[t];
      if (other == kNoFace || !(arcDistance(arcs, own, other) > kSlitArc)) continue;
      Vec2 x{double(i + buckets.ox), double(j + buckets.oy)},
          y{double(i + di + buckets.ox), double(j + dj + buckets.oy)};
      if (crossesBoundary(buckets, q, edges, x, interior ? y : closestOnEdge(q, edges, other, y))) return true;
    }
  return false;
}

// Opens a large hole (see fillHoles) along its mouth: the cheapest 8-connected chain of samples joining the
// hole to the outside, found by Dijkstra from the hole (ties: lowest sample index first). A band or dilated
// sample costs 1; an interior sample costs kInteriorMouthCost and may be crossed only within kMouthDistance
// of the chart boundary and where it is torn across a slit (tornAcrossSlit), so the chain follows the slit
// where two parts of the uv boundary come within a sample of each other, never a fresh cut through the
// chart; other enclosed undefined samples cost nothing.
// The chain's samples (and the hole sample it starts from) become undefined and forbidden to dilation, and
// they and the hole join the outside.
// Returns false when no such chain exists: the chart is undersampled there and stays an annulus.
bool openHole(Grid& grid, const std::vector<uint32_t>& hole, std::vector<uint8_t>& outside, const BoundaryArcs& arcs,
              const EdgeBuckets& buckets, const std::vector<Vec2>& q,
              const std::vector<std::pair<uint32_t, uint32_t>>& edges) {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<float> cost(grid.kind.size(), inf);
  std::vector<uint32_t> from(grid.kind.size(), kNoFace);
  using Entry = std::pair<float, uint32_t>;
  std::vector<Entry> heap;
  auto later = [](const Entry& a, const Entry& b) { return a > b; };
  for (uint32_t h : hole) {
    cost[h] = 0;
    from[h] = h;
    heap.push_back({0.0f, h});
  }
  std::make_heap(heap.begin(), heap.end(), later);
  uint32_t reached = kNoFace;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    auto [c, idx] = heap.back();
    heap.pop_back();
    if (c > cost[idx]) continue;
    if (outside[idx]) {
      reached = idx;
      break;
    }
    int i = int(idx % uint32_t(grid.width)), j = int(idx / uint32_t(grid.width));
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        int x = i + di, y = j + dj;
        if (!(di || dj) || x < 0 || y < 0 || x >= grid.width || y >= grid.height) continue;
        uint32_t n = uint32_t(grid.index(x, y));
        float step = 0;
        switch (grid.kind[n]) {
          case SampleKind::Undefined:
            step = 0;
            break;
          case SampleKind::Interior:
            if (!(grid.near_dist[n] <= kMouthDistance) || !tornAcrossSlit(grid, arcs, buckets, q, edges, n)) continue;
            step = kInteriorMouthCost;
            break;
          default:
            step = 1;
            break;
        }
        if (!(c + step < cost[n])) continue;
        cost[n] = c + step;
        from[n] = idx;
        heap.push_back({cost[n], n});
        std::push_heap(heap.begin(), heap.end(), later);
      }
  }
  if (reached == kNoFace) return false;
  uint32_t at = from[reached];
  for (; from[at] != at; at = from[at]) {
    grid.kind[at] = SampleKind::Undefined;
    grid.face[at] = kNoFace;
    grid.forbidden[at] = 1;
    outside[at] = 1;
  }
  grid.forbidden[at] = 1;  // the hole's end of the chain, so dilation cannot close the hole off again
  for (uint32_t h : hole) outside[h] = 1;
  return true;
}

// Holes: undefined samples that no 8-connected path of undefined samples joins to the grid border. (Two
// undefined samples diagonal in a quad are joined: such a quad holds no triangle.) A hole appears where the
// boundary band closes a notch of the chart narrower than a sample; it is filled like the band, with the
// closest boundary point, so the discrete chart stays a disk. Returns whether anything changed.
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
  // that surface, so it is opened at its mouth instead (openHole), or, where no mouth is found, left as a
  // hole, and the raster is not a disk.
  bool changed = false;
  std::vector<uint8_t> seen(grid.kind.size(), 0);
  std::vector<uint32_t> component;
  BoundaryArcs arcs;
  EdgeBuckets buckets;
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
          if (seen[n] || outside[n] || grid.kind[n] != SampleKind::Undefined) continue;
          seen[n] = 1;
          stack.push_back(uint32_t(n));
        }
    }
    std::sort(component.begin(), component.end());
    if (grid.near_dist.empty()) nearBoundary(grid, ox, oy, q, p, edges);
    bool notch = true;
    for (size_t k = 0; k < component.size() && notch; ++k) notch = grid.near_dist[component[k]] <= kNotchDistance;
    if (!notch) {
      if (arcs.loop.empty()) {
        arcs = boundaryArcs(q, edges);
        buckets = bucketEdges(grid, ox, oy, q, edges);
      }
      changed = openHole(grid, component, outside, arcs, buckets, q, edges) || changed;
      continue;
    }
    for (uint32_t idx : component) {
      grid.kind[idx] = SampleKind::Boundary;
      grid.position[idx] = grid.near_position[idx];
      grid.anchor[idx] = grid.near_edge[idx];
      grid.face[idx] = kNoFace;
    }
    changed = true;
  }
  return changed;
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
        uint32_t anchor = grid.anchor[grid.index(i, j)];
        for (int c = 0; c < n; ++c) {
          if (!(best_mask >> c & 1)) continue;
          size_t idx = grid.index(cand_x[c], cand_y[c]);
          grid.kind[idx] = SampleKind::Dilated;
          grid.position[idx] = pos;
          grid.anchor[idx] = anchor;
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

ChartRaster rasterizeChart(const Mesh& mesh, const Chart& chart, const ChartParam& param, double scale, int orientation,
                           int orientations) {
  return rasterizeChart(mesh, chart, param, scale, orientation, orientations, chartBoundaryEdges(param));
}

ChartRaster rasterizeChart(const Mesh& mesh, const Chart& chart, const ChartParam& param, double scale, int orientation,
                           int orientations, const UvEdges& edges) {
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
  grid.anchor.assign(grid.kind.size(), kNoFace);

  interiorRasterize(grid, ox, oy, q, p, param, chart);
  boundaryRasterize(grid, ox, oy, q, p, edges);
  dilate(grid);
  // Hole filling and dilation alternate until neither changes anything.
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
        case SampleKind::Interior:
          ++out.interior;
          break;
        case SampleKind::Boundary:
          ++out.boundary;
          break;
        case SampleKind::Dilated:
          ++out.dilated;
          break;
        default:
          break;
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
    return i >= 0 && j >= 0 && i < w && j < h &&
           raster.kind[size_t(j) * size_t(w) + size_t(i)] != SampleKind::Undefined;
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
