// §4.5 Geometry image zippering (Sander et al. 2003): cut-nodes mapped to distinct boundary samples of every
// chart that meets them (closest in 3D, cut-path order kept), discrete cut-paths snapped to the continuous
// cut-paths, then the two discrete cut-paths of each cut-path unified by a greedy lock-step traversal.
#include "zipper.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <map>
#include <string>

#include "reconstruct.h"
#include "union_find.h"

namespace mcgim {
namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;
constexpr int kMaxRepairRounds = 8;

Vec3 toVec3(Float3 f) { return {f[0], f[1], f[2]}; }
double distance(const Float3& a, const Float3& b) { return length(toVec3(a) - toVec3(b)); }

std::vector<uint32_t> uniqueCharts(std::vector<uint32_t> charts) {
  std::sort(charts.begin(), charts.end());
  charts.erase(std::unique(charts.begin(), charts.end()), charts.end());
  return charts;
}

// The charts with a sample that zippering moved more than `max_spacings` median spacings of its chart (the
// 3D distance between 4-neighbours of one chart in `before`).
std::vector<uint32_t> movedTooFar(const GeometryImage& before, const GeometryImage& after, double max_spacings) {
  std::vector<std::vector<float>> spacing(before.chart_count);
  for (int y = 0; y < before.height; ++y)
    for (int x = 0; x < before.width; ++x) {
      if (!before.defined(x, y)) continue;
      const size_t i = before.index(x, y);
      const uint32_t c = before.chart[i];
      if (c >= spacing.size()) continue;
      for (auto [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (!before.defined(x + dx, y + dy)) continue;
        const size_t j = before.index(x + dx, y + dy);
        if (before.chart[j] == c) spacing[c].push_back(float(distance(before.position[i], before.position[j])));
      }
    }
  std::vector<double> limit(spacing.size(), std::numeric_limits<double>::infinity());
  for (size_t c = 0; c < spacing.size(); ++c) {
    auto& v = spacing[c];
    if (v.empty()) continue;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    limit[c] = max_spacings * v[v.size() / 2];
  }
  std::vector<uint32_t> far;
  for (size_t i = 0; i < before.size(); ++i) {
    if (!before.defined(i) || before.chart[i] >= limit.size()) continue;
    if (distance(before.position[i], after.position[i]) > limit[before.chart[i]]) far.push_back(before.chart[i]);
  }
  return uniqueCharts(std::move(far));
}

Vec3 closestOnPolyline(const std::vector<Vec3>& poly, Vec3 p) {
  Vec3 best = poly.front();
  double best_d = length2(p - best);
  for (size_t k = 0; k + 1 < poly.size(); ++k) {
    Vec3 a = poly[k], e = poly[k + 1] - a;
    double len2 = length2(e);
    double t = len2 > 0 ? std::clamp(dot(p - a, e) / len2, 0.0, 1.0) : 0.0;
    Vec3 c = a + e * t;
    double d = length2(p - c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

// Boundary halfedges of the §3 reconstruction: next[s] is the sample after s on its chart's boundary loop
// (counter-clockwise, chart on the left), kNone off the boundary. The diagonal choice of a full quad does not
// matter: its four sides are its only halfedges seen from outside.
Result<std::vector<uint32_t>> boundaryNext(const GeometryImage& im) {
  std::vector<uint64_t> half;
  half.reserve(im.size() * 3);
  for (int y = 0; y + 1 < im.height; ++y) {
    for (int x = 0; x + 1 < im.width; ++x) {
      uint32_t corner[4] = {uint32_t(im.index(x, y)), uint32_t(im.index(x + 1, y)), uint32_t(im.index(x + 1, y + 1)),
                            uint32_t(im.index(x, y + 1))};
      uint32_t def[4];
      int n = 0;
      for (uint32_t s : corner)
        if (im.defined(s)) def[n++] = s;
      if (n < 3) continue;
      for (int k = 0; k < n; ++k) half.push_back(uint64_t(def[k]) << 32 | def[(k + 1) % n]);
    }
  }
  std::sort(half.begin(), half.end());
  std::vector<uint32_t> next(im.size(), kNone);
  for (uint64_t h : half) {
    uint32_t from = uint32_t(h >> 32), to = uint32_t(h & 0xFFFFFFFFu);
    if (std::binary_search(half.begin(), half.end(), uint64_t(to) << 32 | from)) continue;
    if (next[from] != kNone)
      return makeError(ErrorCode::Budget,
                       "zipper: chart " + std::to_string(im.chart[from]) +
                           " is not a disk (a boundary sample is pinched); use a larger budget",
                       {im.chart[from]});
    next[from] = to;
  }
  return next;
}

// One place where a chart's boundary loop passes a cut-node; the cut-path leaving it counter-clockwise.
struct Occurrence {
  uint32_t node = 0;      // index into Charts::cut_nodes
  uint32_t path = 0;      // the cut-path leaving the node along the chart boundary
  bool reversed = false;  // the chart is the path's right side (the loop runs end -> start)
  uint32_t loop_pos = 0;  // the cut-node sample: position in the discrete loop
};

// Cut-node samples: occurrence k goes to loop position pos[k], strictly increasing around the loop from an
// anchor (the occurrence closest to any sample, at its closest sample), minimizing the summed squared 3D
// distances. Requires occ.size() <= loop.size().
void placeCutNodes(const std::vector<Vec3>& node_pos, const std::vector<uint32_t>& loop,
                   const std::vector<Vec3>& position, std::vector<Occurrence>& occ) {
  size_t n = loop.size(), m = occ.size();
  auto cost = [&](size_t k, size_t t) { return length2(position[loop[t]] - node_pos[occ[k].node]); };
  size_t anchor = 0, anchor_t = 0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < m; ++k)
    for (size_t t = 0; t < n; ++t)
      if (double c = cost(k, t); c < best) {
        best = c;
        anchor = k;
        anchor_t = t;
      }
  const double inf = std::numeric_limits<double>::infinity();
  // d[q][r]: best cost of occurrences anchor+1 .. anchor+q with the q-th at loop offset r from the anchor.
  std::vector<std::vector<double>> d(m, std::vector<double>(n, inf));
  std::vector<std::vector<uint32_t>> from(m, std::vector<uint32_t>(n, 0));
  d[0][0] = 0;
  for (size_t q = 1; q < m; ++q) {
    size_t k = (anchor + q) % m;
    double run = inf;
    uint32_t arg = 0;
    for (size_t r = 1; r < n; ++r) {
      if (d[q - 1][r - 1] < run) {
        run = d[q - 1][r - 1];
        arg = uint32_t(r - 1);
      }
      if (run == inf) continue;
      d[q][r] = run + cost(k, (anchor_t + r) % n);
      from[q][r] = arg;
    }
  }
  size_t r = 0;
  if (m > 1) {
    double end_best = inf;
    for (size_t t = 0; t < n; ++t)
      if (d[m - 1][t] < end_best) {
        end_best = d[m - 1][t];
        r = t;
      }
  }
  for (size_t q = m; q-- > 0;) {
    occ[(anchor + q) % m].loop_pos = uint32_t((anchor_t + r) % n);
    if (q > 0) r = from[q][r];
  }
}

// Welded vertex of each defined sample: samples with bit-identical positions share one (kNone: undefined).
std::vector<uint32_t> weldIds(const GeometryImage& im, uint32_t& count) {
  std::vector<uint32_t> order;
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s)) order.push_back(uint32_t(s));
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {  // a total order: one result
    return im.position[a] != im.position[b] ? im.position[a] < im.position[b] : a < b;
  });
  std::vector<uint32_t> id(im.size(), kNone);
  count = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && im.position[order[k]] != im.position[order[k - 1]]) ++count;
    id[order[k]] = count;
  }
  if (!order.empty()) ++count;
  return id;
}

// The watertightness test of reconstruct.h on the welded reconstruction, per welded vertex: after dropping
// degenerate and duplicate triangles, the triangles around it must form one fan, closed unless the vertex
// lies on the mesh boundary. Returns the welded ids that fail.
std::vector<uint32_t> badWeldedVertices(const GeometryImage& im, const std::vector<uint32_t>& id, uint32_t count,
                                        const std::vector<uint8_t>& on_boundary_id) {
  std::vector<std::array<uint32_t, 4>> faces;  // sorted ids, then the face's position in `oriented`
  std::vector<Face> oriented;
  std::array<Face, 2> quad;
  for (int y = 0; y + 1 < im.height; ++y)
    for (int x = 0; x + 1 < im.width; ++x) {
      int n = quadTriangles(im, x, y, quad);
      for (int k = 0; k < n; ++k) {
        Face f{id[quad[k][0]], id[quad[k][1]], id[quad[k][2]]};
        if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
        Face key = f;
        std::sort(key.begin(), key.end());
        faces.push_back({key[0], key[1], key[2], uint32_t(oriented.size())});
        oriented.push_back(f);
      }
    }
  std::sort(faces.begin(), faces.end());
  // Link edges (vertex, from, to) of the kept faces.
  std::vector<std::array<uint32_t, 3>> link;
  for (size_t k = 0; k < faces.size(); ++k) {
    if (k > 0 && faces[k][0] == faces[k - 1][0] && faces[k][1] == faces[k - 1][1] && faces[k][2] == faces[k - 1][2])
      continue;
    const Face& f = oriented[faces[k][3]];
    for (int c = 0; c < 3; ++c) link.push_back({f[c], f[(c + 1) % 3], f[(c + 2) % 3]});
  }
  std::sort(link.begin(), link.end());
  std::vector<uint32_t> bad;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (size_t k = 0; k < link.size();) {
    size_t e = k;
    while (e < link.size() && link[e][0] == link[k][0]) ++e;
    uint32_t v = link[k][0];
    edges.clear();
    for (size_t t = k; t < e; ++t) edges.emplace_back(link[t][1], link[t][2]);
    k = e;
    // One fan: every neighbour leaves at most once and enters at most once, and the edges chain into a
    // single path (open fan) or a single cycle (closed fan).
    std::sort(edges.begin(), edges.end());
    bool ok = true;
    for (size_t t = 1; t < edges.size() && ok; ++t) ok = edges[t].first != edges[t - 1].first;
    std::vector<uint32_t> tos;
    for (auto [a, b] : edges) tos.push_back(b);
    std::sort(tos.begin(), tos.end());
    for (size_t t = 1; t < tos.size() && ok; ++t) ok = tos[t] != tos[t - 1];
    if (ok) {
      uint32_t start = edges[0].first;
      size_t starts = 0;
      for (auto [a, b] : edges)
        if (!std::binary_search(tos.begin(), tos.end(), a)) {
          start = a;
          ++starts;
        }
      ok = starts <= 1 && (starts == 0 || on_boundary_id[v]);
      size_t steps = 0;
      for (uint32_t at = start; ok && steps <= edges.size(); ++steps) {
        auto it = std::lower_bound(edges.begin(), edges.end(), std::make_pair(at, uint32_t(0)));
        if (it == edges.end() || it->first != at) break;
        at = it->second;
        if (starts == 0 && at == start) {
          ++steps;
          break;
        }
      }
      ok = ok && steps == edges.size();
    }
    if (!ok) bad.push_back(v);
  }
  (void)count;
  return bad;
}

// Samples of different clusters can end at the same point, and the welded reconstruction would join them
// into a pinched vertex: snapping two samples of a mesh-boundary chain to the same polyline corner, or a
// cut-node moved onto a sample that already sat exactly at that vertex. Samples sharing a final position
// are grouped by cluster and as dilation's copies (neighbours of one chart with equal sampled positions,
// meant to weld); every group
// but one (the one holding a cut-node sample, else the one with the smallest sample) moves a thousandth of
// the way towards its smallest sample's sampled position, or, where that is the shared point, towards the
// mean of that sample's defined grid neighbours in its chart: far below the sample spacing.
void separateAccidentalWelds(const GeometryImage& sampled, const std::vector<uint8_t>& is_node_sample, UnionFind& uf,
                             GeometryImage& im) {
  std::vector<uint32_t> order;
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s)) order.push_back(uint32_t(s));
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {  // a total order: one result
    return im.position[a] != im.position[b] ? im.position[a] < im.position[b] : a < b;
  });
  // Dilation's copies: neighbours in one chart with equal sampled positions.
  auto copies = [&](uint32_t a, uint32_t b) {
    int ax = int(a % uint32_t(im.width)), ay = int(a / uint32_t(im.width));
    int bx = int(b % uint32_t(im.width)), by = int(b / uint32_t(im.width));
    return std::abs(ax - bx) <= 1 && std::abs(ay - by) <= 1 && sampled.chart[a] == sampled.chart[b] &&
           sampled.position[a] == sampled.position[b];
  };
  std::vector<uint32_t> run;
  for (size_t k = 0; k < order.size();) {
    size_t e = k + 1;
    while (e < order.size() && im.position[order[e]] == im.position[order[k]]) ++e;
    if (e - k > 1) {
      run.assign(order.begin() + long(k), order.begin() + long(e));  // ascending sample index
      size_t n = run.size();
      UnionFind groups(n);
      for (size_t a = 0; a < n; ++a)
        for (size_t b = a + 1; b < n; ++b)
          if (uf.find(run[a]) == uf.find(run[b]) || copies(run[a], run[b])) groups.unite(uint32_t(a), uint32_t(b));
      uint32_t keep = 0;
      for (size_t a = 0; a < n; ++a)
        if (is_node_sample[run[a]]) {
          keep = groups.find(uint32_t(a));
          break;
        }
      for (size_t a = 0; a < n; ++a) {
        uint32_t g = groups.find(uint32_t(a));
        if (g == keep || g != a) continue;  // a is the smallest sample of its group
        uint32_t s = run[a];
        Vec3 shared = toVec3(im.position[s]), back = toVec3(sampled.position[s]);
        if (sampled.position[s] == im.position[s]) {
          int x = int(s % uint32_t(im.width)), y = int(s / uint32_t(im.width)), count = 0;
          Vec3 sum{};
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if (!(dx || dy) || !sampled.defined(x + dx, y + dy)) continue;
              size_t t = sampled.index(x + dx, y + dy);
              if (sampled.chart[t] != sampled.chart[s] || sampled.position[t] == sampled.position[s]) continue;
              sum += toVec3(sampled.position[t]);
              ++count;
            }
          if (count > 0) back = sum / double(count);
        }
        Float3 moved = im.position[s];
        for (double t = 1e-3; t <= 1.0 && moved == im.position[s]; t *= 10) {
          Vec3 q = shared + (back - shared) * t;
          moved = Float3{float(q.x), float(q.y), float(q.z)};
        }
        for (size_t b = 0; b < n; ++b)
          if (groups.find(uint32_t(b)) == g) im.position[run[b]] = moved;
      }
    }
    k = e;
  }
}

}  // namespace

namespace {

// The samples through zippering: positions, unified clusters and the discrete cut-paths.
struct ZipperState {
  std::vector<Vec3> position;           // per sample; undefined samples at the origin
  UnionFind uf;                         // unified samples; each root is its cluster's smallest sample
  std::vector<uint8_t> is_node_sample;  // per sample: a cut-node sample
  // Discrete cut-paths: for each cut-path, the chain in its left chart and (reversed) in its right chart,
  // both from the start node's sample to the end node's sample.
  std::vector<std::vector<uint32_t>> chain_left, chain_right;

  ZipperState(const GeometryImage& im, size_t cut_paths)
      : position(im.size()),
        uf(im.size()),
        is_node_sample(im.size(), 0),
        chain_left(cut_paths),
        chain_right(cut_paths) {
    for (size_t s = 0; s < im.size(); ++s)
      if (im.defined(s)) position[s] = {im.position[s][0], im.position[s][1], im.position[s][2]};
  }
};

// The cut-nodes and cut-paths of Charts, looked up by mesh vertex.
struct CutGraph {
  std::vector<int32_t> node_of_vertex;  // per mesh vertex: its index in Charts::cut_nodes, -1 for none
  std::vector<Vec3> node_pos;           // per cut-node: its mesh position
  // Per directed mesh edge leaving a cut-node: the cut-path along it, and whether that traverses the path
  // end -> start (the path's right chart).
  std::map<std::pair<uint32_t, uint32_t>, std::pair<uint32_t, bool>> path_by_first_edge;
};

// BadUsage unless the sampled image's arrays fit its grid and its defined samples name charts below chart_count.
Status checkSampledImage(const GeometryImage& im, size_t chart_count) {
  if (im.position.size() != im.size() || im.chart.size() != im.size())
    return makeError(ErrorCode::BadUsage, "zipper: malformed sampled image");
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s) && im.chart[s] >= chart_count)
      return makeError(ErrorCode::BadUsage, "zipper: sample chart id out of range");
  return okStatus();
}

// Discrete boundary loops, one per chart, each starting at its smallest sample index (Budget: a chart that is
// not a disk).
Result<std::vector<std::vector<uint32_t>>> boundaryLoops(const GeometryImage& im, size_t chart_count) {
  auto next_or = boundaryNext(im);
  if (!next_or) return next_or.error();
  const std::vector<uint32_t>& next = *next_or;
  std::vector<std::vector<uint32_t>> loops(chart_count);
  std::vector<uint8_t> visited(im.size(), 0);
  for (size_t s = 0; s < im.size(); ++s) {
    if (next[s] == kNone || visited[s]) continue;
    uint32_t c = im.chart[s];
    if (!loops[c].empty())
      return makeError(
          ErrorCode::Budget,
          "zipper: chart " + std::to_string(c) + " is not a disk (several boundary loops); use a larger budget", {c});
    for (uint32_t t = uint32_t(s); !visited[t]; t = next[t]) {
      if (next[t] == kNone || im.chart[t] != c)
        return makeError(ErrorCode::Internal, "zipper: open boundary chain in chart " + std::to_string(c));
      visited[t] = 1;
      loops[c].push_back(t);
    }
  }
  return loops;
}

// The cut graph of `charts` (BadUsage: a cut-node out of range, a cut-path of fewer than 2 vertices).
Result<CutGraph> cutGraph(const Mesh& mesh, const Charts& charts) {
  CutGraph g;
  g.node_of_vertex.assign(mesh.positions.size(), -1);
  g.node_pos.resize(charts.cut_nodes.size());
  for (size_t k = 0; k < charts.cut_nodes.size(); ++k) {
    uint32_t v = charts.cut_nodes[k];
    if (v >= mesh.positions.size()) return makeError(ErrorCode::BadUsage, "zipper: cut-node out of range");
    g.node_of_vertex[v] = int32_t(k);
    g.node_pos[k] = mesh.positions[v];
  }
  for (uint32_t p = 0; p < charts.cut_paths.size(); ++p) {
    const CutPath& cp = charts.cut_paths[p];
    if (cp.vertices.size() < 2) return makeError(ErrorCode::BadUsage, "zipper: cut-path with fewer than 2 vertices");
    size_t l = cp.vertices.size() - 1;
    g.path_by_first_edge[{cp.vertices[0], cp.vertices[1]}] = {p, false};
    if (cp.right != CutPath::kNoChart) g.path_by_first_edge[{cp.vertices[l], cp.vertices[l - 1]}] = {p, true};
  }
  return g;
}

// The cut-nodes on chart c's boundary, in boundary order, each with the cut-path leaving it (BadUsage: a
// cut-node left along no cut-path, or a chart without cut-nodes).
Result<std::vector<Occurrence>> chartOccurrences(const Mesh& mesh, const Charts& charts, const CutGraph& graph,
                                                 size_t c) {
  const std::vector<uint32_t>& boundary = charts.charts[c].boundary;
  std::vector<Occurrence> occ;
  for (size_t k = 0; k < boundary.size(); ++k) {
    uint32_t v = boundary[k];
    if (v >= mesh.positions.size() || graph.node_of_vertex[v] < 0) continue;
    auto it = graph.path_by_first_edge.find({v, boundary[(k + 1) % boundary.size()]});
    if (it == graph.path_by_first_edge.end())
      return makeError(ErrorCode::BadUsage,
                       "zipper: chart " + std::to_string(c) + " boundary leaves a cut-node along no cut-path");
    occ.push_back({uint32_t(graph.node_of_vertex[v]), it->second.first, it->second.second, 0});
  }
  if (occ.empty()) return makeError(ErrorCode::BadUsage, "zipper: chart " + std::to_string(c) + " has no cut-node");
  return occ;
}

// §4.5 cut-nodes of one chart: each placed occurrence's sample moves to its cut-node and joins the node's
// first sample (node_first_sample); the loop stretch to the next occurrence becomes the discrete cut-path of
// the chart's side (BadUsage: a cut-path twice on one side). Returns the cut-node samples.
Result<size_t> addChartCutPaths(const CutGraph& graph, const std::vector<uint32_t>& loop,
                                const std::vector<Occurrence>& occ, std::vector<uint32_t>& node_first_sample,
                                ZipperState& z) {
  size_t m = occ.size(), n = loop.size();
  for (size_t k = 0; k < m; ++k) {
    uint32_t s = loop[occ[k].loop_pos];
    z.is_node_sample[s] = 1;
    z.position[s] = graph.node_pos[occ[k].node];
    if (node_first_sample[occ[k].node] == kNone) node_first_sample[occ[k].node] = s;
    z.uf.unite(node_first_sample[occ[k].node], s);
    size_t len = (occ[(k + 1) % m].loop_pos + n - occ[k].loop_pos) % n;
    if (len == 0) len = n;  // a single cut-node: the chain runs once around the loop
    std::vector<uint32_t> chain(len + 1);
    for (size_t t = 0; t <= len; ++t) chain[t] = loop[(occ[k].loop_pos + t) % n];
    auto& slot = occ[k].reversed ? z.chain_right[occ[k].path] : z.chain_left[occ[k].path];
    if (!slot.empty())
      return makeError(ErrorCode::BadUsage,
                       "zipper: cut-path " + std::to_string(occ[k].path) + " appears twice on one side");
    if (occ[k].reversed) std::reverse(chain.begin(), chain.end());
    slot = std::move(chain);
  }
  return m;
}

// §4.5 cut-nodes of every chart mapped to distinct samples of its loop (placeCutNodes) and the discrete
// cut-paths between them (Budget: a loop with fewer samples than cut-nodes, or than 3).
Status discreteCutPaths(const Mesh& mesh, const Charts& charts, const CutGraph& graph,
                        const std::vector<std::vector<uint32_t>>& loops, ZipperState& z, ZipperedImage& out,
                        Progress& progress) {
  const size_t chart_count = charts.charts.size();
  std::vector<uint32_t> node_first_sample(charts.cut_nodes.size(), kNone);
  for (size_t c = 0; c < chart_count; ++c) {
    auto occ = chartOccurrences(mesh, charts, graph, c);
    if (!occ) return occ.error();
    const std::vector<uint32_t>& loop = loops[c];
    if (loop.size() < std::max<size_t>(occ->size(), 3))
      return makeError(ErrorCode::Budget,
                       "zipper: chart " + std::to_string(c) + " has " + std::to_string(loop.size()) +
                           " boundary samples for " + std::to_string(occ->size()) + " cut-nodes; use a larger budget",
                       {uint32_t(c)});
    placeCutNodes(graph.node_pos, loop, z.position, *occ);
    auto placed = addChartCutPaths(graph, loop, *occ, node_first_sample, z);
    if (!placed) return placed.error();
    out.cut_node_samples += *placed;
    progress.update(0.5 * double(c + 1) / double(chart_count));
  }
  return okStatus();
}

// Cut-path cp's continuous polyline (its mesh vertices' positions), into `poly`.
void cutPathPolyline(const Mesh& mesh, const CutPath& cp, std::vector<Vec3>& poly) {
  poly.resize(cp.vertices.size());
  for (size_t k = 0; k < poly.size(); ++k) poly[k] = mesh.positions[cp.vertices[k]];
}

// §4.5 snap: every sample strictly inside a discrete cut-path moves to the closest point of its cut-path; the
// samples of open cut-paths are marked on the mesh boundary (BadUsage: a cut-path missing from a chart boundary).
Status snapToCutPaths(const Mesh& mesh, const Charts& charts, size_t samples, ZipperState& z, ZipperedImage& out) {
  out.on_mesh_boundary.assign(samples, 0);
  std::vector<Vec3> poly;
  for (size_t p = 0; p < charts.cut_paths.size(); ++p) {
    const CutPath& cp = charts.cut_paths[p];
    bool open = cp.right == CutPath::kNoChart;
    if (z.chain_left[p].empty() || (!open && z.chain_right[p].empty()))
      return makeError(ErrorCode::BadUsage,
                       "zipper: cut-path " + std::to_string(p) + " is missing from a chart boundary");
    cutPathPolyline(mesh, cp, poly);
    for (auto* chain : {&z.chain_left[p], &z.chain_right[p]}) {
      for (size_t t = 0; t < chain->size(); ++t) {
        uint32_t s = (*chain)[t];
        if (open) out.on_mesh_boundary[s] = 1;
        if (t == 0 || t + 1 == chain->size()) continue;
        z.position[s] = closestOnPolyline(poly, z.position[s]);
        ++out.snapped_samples;
      }
    }
  }
  return okStatus();
}

// §4.5 unify of one cut-path: lock-step traversal of its chains a (left) and b (right) from the start node's
// samples. Advancing one chain moves its next sample onto the current cluster; advancing both starts a new
// cluster at the left chain's sample, moving the right one. The move that alters its updated sample least
// wins (ties: both, left, right). The last cluster is the end node's. `clusters` receives those made by
// advancing both chains.
void unifyChains(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b, ZipperState& z,
                 std::vector<std::vector<uint32_t>>& clusters) {
  std::vector<Vec3>& position = z.position;
  size_t ma = a.size() - 1, mb = b.size() - 1, i = 0, j = 0;
  uint32_t current = a[0];
  clusters.clear();
  while (i < ma || j < mb) {
    const double inf = std::numeric_limits<double>::infinity();
    bool finish = i + 1 == ma && j + 1 == mb;
    double cost_both = (i + 1 < ma && j + 1 < mb) ? length(position[a[i + 1]] - position[b[j + 1]]) : inf;
    double cost_a = i + 1 < ma ? length(position[a[i + 1]] - position[current]) : inf;
    double cost_b = j + 1 < mb ? length(position[b[j + 1]] - position[current]) : inf;
    if (finish) {
      i = ma;
      j = mb;
      break;
    }
    if (cost_both <= cost_a && cost_both <= cost_b) {
      ++i;
      ++j;
      position[b[j]] = position[a[i]];
      z.uf.unite(a[i], b[j]);
      current = a[i];
      clusters.push_back({a[i], b[j]});
    } else if (cost_a <= cost_b) {
      ++i;
      position[a[i]] = position[current];
      z.uf.unite(current, a[i]);
      if (!clusters.empty()) clusters.back().push_back(a[i]);
    } else {
      ++j;
      position[b[j]] = position[current];
      z.uf.unite(current, b[j]);
      if (!clusters.empty()) clusters.back().push_back(b[j]);
    }
  }
}

// Accuracy (beyond the paper, which keeps one sample's position): each cluster the traversal made moves to the
// point of the continuous cut-path `poly` closest to the mean of its members' snapped positions, so both
// charts' samples move about equally and stay on the cut-path. The node clusters keep the node's position.
void meanClusterPositions(const std::vector<std::vector<uint32_t>>& clusters, const std::vector<Vec3>& poly,
                          const std::vector<Vec3>& snapped, std::vector<Vec3>& position) {
  for (const auto& cluster : clusters) {
    Vec3 mean{};
    for (uint32_t s : cluster) mean += snapped[s];
    Vec3 q = closestOnPolyline(poly, mean / double(cluster.size()));
    for (uint32_t s : cluster) position[s] = q;
  }
}

// §4.5 unify of every cut-path between two charts (unifyChains), then (ZipperOptions::mean_positions) the
// clusters' mean positions.
void unifyCutPaths(const Mesh& mesh, const Charts& charts, const ZipperOptions& options, ZipperState& z,
                   Progress& progress) {
  const std::vector<Vec3> snapped = z.position;
  std::vector<std::vector<uint32_t>> clusters;  // of one cut-path, made by advancing both chains
  std::vector<Vec3> poly;
  for (size_t p = 0; p < charts.cut_paths.size(); ++p) {
    if (charts.cut_paths[p].right == CutPath::kNoChart) continue;
    unifyChains(z.chain_left[p], z.chain_right[p], z, clusters);
    if (options.mean_positions) {
      cutPathPolyline(mesh, charts.cut_paths[p], poly);
      meanClusterPositions(clusters, poly, snapped, z.position);
    }
    progress.update(0.5 + 0.5 * double(p + 1) / double(charts.cut_paths.size()));
  }
}

// The zippered image: every defined sample of `im` at its cluster root's position, in float, with accidental
// welds separated (separateAccidentalWelds).
void weldClusters(const GeometryImage& im, ZipperState& z, GeometryImage& out) {
  out = im;
  for (size_t s = 0; s < im.size(); ++s) {
    if (!im.defined(s)) continue;
    Vec3 q = z.position[z.uf.find(uint32_t(s))];
    out.position[s] = Float3{float(q.x), float(q.y), float(q.z)};
  }
  separateAccidentalWelds(im, z.is_node_sample, z.uf, out);
}

// The welded vertices of out.image (weldIds: ids into `id`, `count` of them) that fail the fan test
// (badWeldedVertices); vertices with a sample on the mesh boundary may have an open fan.
std::vector<uint32_t> pinchedVertices(const GeometryImage& im, const ZipperedImage& out, std::vector<uint32_t>& id,
                                      uint32_t& count) {
  count = 0;
  id = weldIds(out.image, count);
  std::vector<uint8_t> boundary_id(count, 0);
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s) && out.on_mesh_boundary[s]) boundary_id[id[s]] = 1;
  return badWeldedVertices(out.image, id, count, boundary_id);
}

// One repair round: every defined sample not yet in a cluster, with a pinched welded vertex (is_bad) among
// itself and its in-chart 8-neighbours, joins the cluster among those neighbours that it touches most (at least
// twice; ties: the smallest sample). Returns the samples absorbed.
size_t absorbEnclosedSamples(const GeometryImage& im, const std::vector<uint32_t>& id,
                             const std::vector<uint8_t>& is_bad, std::vector<uint8_t>& in_cluster, UnionFind& uf,
                             GeometryImage& out) {
  size_t absorbed = 0;
  for (size_t s = 0; s < im.size(); ++s) {
    if (!im.defined(s) || in_cluster[s]) continue;
    int x = int(s % size_t(im.width)), y = int(s / size_t(im.width));
    // Cluster neighbours of an enclosed sample: loop samples of its chart among its 8 neighbours.
    uint32_t nb[8];
    int n = 0;
    bool near_bad = is_bad[id[s]];
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!(dx || dy) || !im.defined(x + dx, y + dy)) continue;
        size_t t = im.index(x + dx, y + dy);
        if (im.chart[t] != im.chart[s]) continue;
        near_bad = near_bad || is_bad[id[t]];
        if (in_cluster[t]) nb[n++] = uint32_t(t);
      }
    if (!near_bad) continue;
    uint32_t best = kNone;
    int best_count = 1;
    for (int a = 0; a < n; ++a) {
      int c = 0;
      for (int b = 0; b < n; ++b) c += id[nb[b]] == id[nb[a]];
      if (c > best_count || (c == best_count && best != kNone && nb[a] < best)) {
        best_count = c;
        best = nb[a];
      }
    }
    if (best == kNone) continue;
    out.position[s] = out.position[best];
    uf.unite(uint32_t(s), best);
    in_cluster[s] = 1;
    ++absorbed;
  }
  return absorbed;
}

// The pinched vertices `bad` that repair could not mend: a Budget error naming their charts, or (with
// keep_on_failure) out.failure and one sample of each in out.bad_samples.
Status reportPinched(const GeometryImage& im, const std::vector<uint32_t>& id, const std::vector<uint32_t>& bad,
                     std::vector<uint8_t>& is_bad, const ZipperOptions& options, ZipperedImage& out) {
  uint32_t s0 = 0;
  while (s0 < im.size() && !(im.defined(s0) && id[s0] == bad[0])) ++s0;
  std::string why = "zipper: chart " + std::to_string(im.chart[s0]) + " cannot be zippered at (" +
                    std::to_string(s0 % uint32_t(im.width)) + ", " + std::to_string(s0 / uint32_t(im.width)) +
                    "): " + std::to_string(bad.size()) + " pinched vertices remain; use a larger budget";
  if (!options.keep_on_failure) {
    std::vector<uint32_t> pinched;
    for (size_t s = 0; s < im.size(); ++s)
      if (im.defined(s) && is_bad[id[s]]) pinched.push_back(im.chart[s]);
    return makeError(ErrorCode::Budget, why, uniqueCharts(std::move(pinched)));
  }
  out.failure = why;
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s) && is_bad[id[s]]) {
      out.bad_samples.push_back(uint32_t(s));
      is_bad[id[s]] = 0;
    }
  return okStatus();
}

// Repair (beyond the paper): unification can contract a boundary run around a sample it encloses (a loop
// turning around one sample, typically at a cut-node), which leaves that sample's fan pinched. Such a sample
// joins the cluster it touches most; rounds repeat until the welded reconstruction passes the watertightness
// test, else the image is too coarse (reportPinched).
Status repairPinchedSamples(const GeometryImage& im, const std::vector<std::vector<uint32_t>>& loops,
                            const ZipperOptions& options, UnionFind& uf, ZipperedImage& out) {
  std::vector<uint8_t> in_cluster(im.size(), 0);  // on a discrete boundary loop, or absorbed into a cluster
  for (const auto& loop : loops)
    for (uint32_t s : loop) in_cluster[s] = 1;
  for (int round = 0;; ++round) {
    uint32_t count = 0;
    std::vector<uint32_t> id;
    std::vector<uint32_t> bad = pinchedVertices(im, out, id, count);
    if (bad.empty()) break;
    std::vector<uint8_t> is_bad(count, 0);
    for (uint32_t v : bad) is_bad[v] = 1;
    const size_t absorbed =
        round < kMaxRepairRounds ? absorbEnclosedSamples(im, id, is_bad, in_cluster, uf, out.image) : 0;
    if (absorbed == 0) return reportPinched(im, id, bad, is_bad, options, out);
    out.repaired_samples += absorbed;
  }
  return okStatus();
}

// A discrete cut-path matched to the wrong stretch of its chart's boundary moves its samples far; no sample
// may move more than max_move_spacings times its chart's median sample spacing (before zippering): Budget
// (remedy Split), or out.failure with keep_on_failure.
Status checkMoves(const GeometryImage& im, const ZipperOptions& options, ZipperedImage& out) {
  if (!out.failure.empty() || !(options.max_move_spacings > 0)) return okStatus();
  std::vector<uint32_t> far = movedTooFar(im, out.image, options.max_move_spacings);
  if (far.empty()) return okStatus();
  std::string why = "zipper: chart " + std::to_string(far.front()) + " has samples moved more than " +
                    std::to_string(int(options.max_move_spacings)) +
                    " sample spacings (a cut-path matched the wrong part of its boundary: the chart's uv nearly "
                    "touches itself); use more charts";
  if (!options.keep_on_failure) return makeError(ErrorCode::Budget, why, far, Error::Remedy::Split);
  out.failure = why;
  return okStatus();
}

// Fans alone do not see a mesh hole zipped shut or two merged: the welded reconstruction's components, genus
// and boundary loops must equal the mesh's (reconstruct.h's acceptance test). Budget naming the charts along
// the mesh's holes, or out.failure with keep_on_failure.
Status checkTopology(const Mesh& mesh, const GeometryImage& im, const ZipperOptions& options, ZipperedImage& out) {
  if (!out.failure.empty()) return okStatus();
  Watertightness water = measureWatertightness(out.image, measureMesh(mesh));
  if (water.watertight) return okStatus();
  std::string why = "zipper: the zippered image changes the surface's topology (" + water.reason +
                    "): a chart or mesh hole is too coarse; use a larger budget";
  if (!options.keep_on_failure) {
    // The charts along the mesh's holes (a hole narrower than a sample closes up).
    std::vector<uint32_t> along_holes;
    for (size_t s = 0; s < im.size(); ++s)
      if (im.defined(s) && out.on_mesh_boundary[s]) along_holes.push_back(im.chart[s]);
    return makeError(ErrorCode::Budget, why, uniqueCharts(std::move(along_holes)));
  }
  out.failure = why;
  return okStatus();
}

// The result's clusters (each sample's root), the mesh-boundary flag spread over each cluster, and the counts
// of unified samples and unique positions.
void recordClusters(const GeometryImage& im, UnionFind& uf, ZipperedImage& out) {
  out.cluster.assign(im.size(), kUndefinedChart);
  std::vector<uint32_t> cluster_size(im.size(), 0);
  for (size_t s = 0; s < im.size(); ++s) {
    if (!im.defined(s)) continue;
    uint32_t root = uf.find(uint32_t(s));
    out.cluster[s] = root;
    ++cluster_size[root];
    if (out.on_mesh_boundary[s]) out.on_mesh_boundary[root] = 1;
  }
  for (size_t s = 0; s < im.size(); ++s)
    if (im.defined(s)) out.on_mesh_boundary[s] = out.on_mesh_boundary[out.cluster[s]];
  std::vector<Float3> defined_positions;
  for (size_t s = 0; s < im.size(); ++s) {
    if (!im.defined(s)) continue;
    if (cluster_size[out.cluster[s]] > 1) ++out.unified_samples;
    defined_positions.push_back(out.image.position[s]);
  }
  tbb::parallel_sort(defined_positions.begin(), defined_positions.end());
  out.unique_positions =
      size_t(std::unique(defined_positions.begin(), defined_positions.end()) - defined_positions.begin());
}

// §4.5 zippering with the given options, once (zipper() retries with the paper's positions).
Result<ZipperedImage> zipperWith(const Mesh& mesh, const Charts& charts, const SampledImage& sampled,
                                 const ZipperOptions& options, Progress& progress) {
  const GeometryImage& im = sampled.image;
  if (Status s = checkSampledImage(im, charts.charts.size()); !s) return s.error();
  progress.stage("zipper");
  auto loops = boundaryLoops(im, charts.charts.size());
  if (!loops) return loops.error();
  auto graph = cutGraph(mesh, charts);
  if (!graph) return graph.error();

  ZipperedImage out;
  ZipperState z(im, charts.cut_paths.size());
  if (Status s = discreteCutPaths(mesh, charts, *graph, *loops, z, out, progress); !s) return s.error();
  if (Status s = snapToCutPaths(mesh, charts, im.size(), z, out); !s) return s.error();
  unifyCutPaths(mesh, charts, options, z, progress);
  weldClusters(im, z, out.image);
  if (Status s = repairPinchedSamples(im, *loops, options, z.uf, out); !s) return s.error();
  if (Status s = checkMoves(im, options, out); !s) return s.error();
  if (Status s = checkTopology(mesh, im, options, out); !s) return s.error();
  recordClusters(im, z.uf, out);
  return out;
}

}  // namespace

Result<ZipperedImage> zipper(const Mesh& mesh, const Topology& /*topology*/, const Charts& charts,
                             const SampledImage& sampled, const ZipperOptions& options, Progress& progress) {
  Result<ZipperedImage> z = zipperWith(mesh, charts, sampled, options, progress);
  // The mean positions can pinch a fan the paper's one-sample positions leave manifold (cow, 64K, 25 charts):
  // then the paper's positions, before giving up.
  const bool failed = z ? !z->failure.empty() : z.error().code == ErrorCode::Budget;
  if (!failed || !options.mean_positions) return z;
  ZipperOptions paper = options;
  paper.mean_positions = false;
  Result<ZipperedImage> retry = zipperWith(mesh, charts, sampled, paper, progress);
  const bool retry_failed = retry ? !retry->failure.empty() : true;
  return retry_failed ? z : std::move(retry);
}

}  // namespace mcgim
