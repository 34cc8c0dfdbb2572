// §4.1 Mesh chartification (Sander, Wood, Gortler, Snyder, Hoppe: "Multi-chart geometry images", SGP 2003).
// Lloyd-Max clustering of faces: phase 1 grows all charts at once by Dijkstra on the dual graph, phase 2 moves
// each seed to its chart's most interior face; bootstrapping adds one seed per round; the chart topology
// constraint keeps every chart a disk. Flat per-face / per-halfedge arrays, a 4-ary heap with lazy deletion,
// all buffers reused across rounds.
#include "chartify.h"

#include <algorithm>
#include <numbers>

namespace mcgim {
namespace {

constexpr uint32_t kNone = Topology::kNone;
constexpr uint32_t kUnassigned = CutPath::kNoChart;
// The chart of the sentinel face DualGraph::neighbour names across a mesh-boundary edge: never a chart, never
// unassigned, so neighbour tests need no branch for the mesh boundary.
constexpr uint32_t kOutside = CutPath::kNoChart - 1;
// Work::vertex_chart of a vertex that faces of two or more charts touch.
constexpr uint32_t kMixed = CutPath::kNoChart - 2;

struct HeapEntry {
  double key;
  uint32_t face;
  uint32_t chart;
};

// Implicit 4-ary min-heap on keys kept apart from payloads, so a sift compares four adjacent keys without
// branches. Equal keys pop in an order fixed by the sequence of pushes and pops alone.
class QuadHeap {
 public:
  void clear() {
    keys_.clear();
    items_.clear();
  }
  bool empty() const { return keys_.empty(); }
  void push(const HeapEntry& e) {
    size_t i = keys_.size();
    keys_.push_back(e.key);
    items_.push_back({e.face, e.chart});
    while (i > 0) {
      size_t p = (i - 1) / 4;
      if (!(e.key < keys_[p])) break;
      keys_[i] = keys_[p];
      items_[i] = items_[p];
      i = p;
    }
    keys_[i] = e.key;
    items_[i] = {e.face, e.chart};
  }
  HeapEntry pop() {
    const HeapEntry top{keys_[0], items_[0].face, items_[0].chart};
    const double key = keys_.back();
    const Item item = items_.back();
    keys_.pop_back();
    items_.pop_back();
    const size_t n = keys_.size();
    if (n == 0) return top;
    size_t i = 0;
    for (;;) {
      const size_t c = 4 * i + 1;
      if (c >= n) break;
      size_t best = c;
      if (c + 4 <= n) {
        const double* k = keys_.data() + c;
        size_t a = k[1] < k[0] ? 1 : 0, b = k[3] < k[2] ? 3 : 2;
        best = c + (k[b] < k[a] ? b : a);
      } else {
        for (size_t j = c + 1; j < n; ++j)
          if (keys_[j] < keys_[best]) best = j;
      }
      if (!(keys_[best] < key)) break;
      keys_[i] = keys_[best];
      items_[i] = items_[best];
      i = best;
    }
    keys_[i] = key;
    items_[i] = item;
    return top;
  }

 private:
  struct Item {
    uint32_t face, chart;
  };
  std::vector<double> keys_;
  std::vector<Item> items_;
};

// Phase 1 adds kTieWeight·|P_F' − P_F| to every edge cost. λ = 1 makes growth inside a flat region free, and
// a flat region would otherwise fill in queue order; with it, flat regions grow in geodesic order (compact),
// while elsewhere it is below the normal term once N_C and N_F' differ by more than about 0.1°.
constexpr double kTieWeight = 1.0 / (1 << 20);

// Per-face and per-halfedge quantities of the dual graph.
struct DualGraph {
  uint32_t faces = 0;
  std::vector<uint32_t> neighbour;  // per halfedge: the face across it, the sentinel `faces` on a mesh boundary
  std::vector<double> length;       // per halfedge: |P_F' − P_F| between the centroids of the two faces
  std::vector<Vec3> normal;         // per face: unit normal N_F (zero for a degenerate face)
  std::vector<double> area;         // per face
  std::vector<uint32_t> vertex_face_offsets;  // vertices+1 offsets into vertex_faces
  std::vector<uint32_t> vertex_faces;         // the faces around each vertex
};

DualGraph makeDualGraph(const Mesh& mesh, const Topology& topology) {
  const size_t nf = mesh.faces.size();
  DualGraph g;
  g.faces = static_cast<uint32_t>(nf);
  g.neighbour.resize(3 * nf);
  g.length.resize(3 * nf);
  g.normal.resize(nf);
  g.area.resize(nf);
  std::vector<Vec3> centroid(nf);
  for (size_t f = 0; f < nf; ++f) {
    const Face& t = mesh.faces[f];
    Vec3 a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
    centroid[f] = (a + b + c) / 3.0;
    Vec3 n = cross(b - a, c - a);
    g.area[f] = 0.5 * length(n);
    g.normal[f] = normalize(n);
  }
  for (size_t h = 0; h < 3 * nf; ++h) {
    uint32_t t = topology.twin[h];
    g.neighbour[h] = t == kNone ? g.faces : Topology::face(t);
    g.length[h] = t == kNone ? 0.0 : length(centroid[Topology::face(t)] - centroid[h / 3]);
  }
  g.vertex_face_offsets = topology.vertex_offsets;
  g.vertex_faces.resize(topology.vertex_halfedges.size());
  for (size_t i = 0; i < g.vertex_faces.size(); ++i) g.vertex_faces[i] = Topology::face(topology.vertex_halfedges[i]);
  return g;
}

// The local disk-preserving rule (see canJoinChart in chartify.h). The chart D is a closed disk and the
// triangle T meets it only in ∂D ∩ ∂T (an interior vertex of D has all its faces, T included, in D).
// D ∪ T is a disk iff D ∩ T is one arc of ∂T: one shared edge whose opposite vertex is off D, or two shared
// edges (the arc a-b-c). Three shared edges make ∂T = ∂D, a closed chart; one edge plus the opposite vertex
// on D is an annulus or a pinch.
// across(h): the chart of the face across halfedge h (anything else on a mesh boundary); faces_around(v, fn):
// calls fn(chart) for the faces around vertex v until fn returns true, and returns whether it did.
template <class Across, class AnyAround>
bool joinRule(const Mesh& mesh, uint32_t face, uint32_t chart, Across across, AnyAround any_around) {
  const bool s0 = across(3 * face) == chart, s1 = across(3 * face + 1) == chart, s2 = across(3 * face + 2) == chart;
  const int shared = s0 + s1 + s2;
  if (shared == 2) return true;
  if (shared != 1) return false;
  const int k = s0 ? 0 : (s1 ? 1 : 2);
  const uint32_t opposite = mesh.faces[face][(k + 2) % 3];
  return !any_around(opposite, [chart](uint32_t c) { return c == chart; });
}

// Buffers of one chartification, reused across rounds.
struct Work {
  QuadHeap heap;
  std::vector<uint32_t> face_chart;  // per face, plus the sentinel entry kOutside
  std::vector<double> pending;       // per face: the smallest key queued for pending_chart since its last failure
  std::vector<uint32_t> pending_chart;
  // Per vertex: the one chart whose faces touch it, kUnassigned for none, kMixed for several; only a
  // kMixed vertex needs the walk around its faces in the topology constraint.
  std::vector<uint32_t> vertex_chart;
  std::vector<uint32_t> order;     // faces in the order phase 1 assigned them
  std::vector<uint32_t> failed;    // faces that failed the topology constraint, in order of failure
  std::vector<Vec3> normal_sum;    // per chart: Σ area·N_F
  std::vector<double> area_sum;    // per chart: Σ area
  std::vector<Vec3> chart_normal;  // per chart: normal_sum / area_sum (length <= 1)
  std::vector<double> dist;
  std::vector<uint8_t> done;
  std::vector<uint8_t> is_seed;
  // Phase 2 searches again only the charts whose face set changed since the previous round.
  std::vector<uint32_t> previous_chart;  // face_chart of the previous round, empty before the first
  std::vector<uint32_t> previous_seed;   // phase 2's seeds of the previous round
  std::vector<uint8_t> dirty;
  std::vector<uint32_t> chart_offsets, chart_faces, cursor;
};

// The work buffers reset for a growth over nf faces from `charts` seeds; face_chart gets its sentinel entry.
void resetGrowth(const DualGraph& g, uint32_t nf, size_t charts, Work& w) {
  w.face_chart.assign(nf + 1, kUnassigned);
  w.face_chart[nf] = kOutside;
  w.pending.assign(nf, std::numeric_limits<double>::infinity());
  w.pending_chart.assign(nf, kUnassigned);
  w.vertex_chart.assign(g.vertex_face_offsets.size() - 1, kUnassigned);
  w.order.clear();
  w.failed.clear();
  w.heap.clear();
  w.normal_sum.assign(charts, Vec3{});
  w.area_sum.assign(charts, 0.0);
  w.chart_normal.assign(charts, Vec3{});
}

// One phase 1 growth in progress (growCharts): the charts' faces, normals and the queue of candidate joins.
struct Growth {
  const Mesh& mesh;
  const DualGraph& g;
  double lambda;
  Work& w;
  uint32_t* face_chart;  // w.face_chart.data()

  // Face f assigned to chart c, in phase 1 order; its vertices' vertex_chart updated. N_C unchanged.
  void take(uint32_t f, uint32_t c) {
    face_chart[f] = c;
    w.order.push_back(f);
    for (uint32_t v : mesh.faces[f]) {
      uint32_t& vc = w.vertex_chart[v];
      vc = vc == kUnassigned ? c : (vc == c ? c : kMixed);
    }
  }

  // Face f joins chart c at distance d: N_C updated, f's unassigned neighbours queued for c at d plus the
  // edge cost.
  void join(uint32_t f, uint32_t c, double d) {
    take(f, c);
    w.normal_sum[c] += g.normal[f] * g.area[f];
    w.area_sum[c] += g.area[f];
    w.chart_normal[c] = w.area_sum[c] > 0 ? w.normal_sum[c] * (1 / w.area_sum[c]) : g.normal[f];
    const Vec3 nc = w.chart_normal[c];
    for (uint32_t h = 3 * f; h < 3 * f + 3; ++h) {
      uint32_t nb = g.neighbour[h];
      if (face_chart[nb] != kUnassigned) continue;
      const double key = d + (std::max(0.0, lambda - dot(nc, g.normal[nb])) + kTieWeight) * g.length[h];
      // A key above one already queued for the same chart would pop only to find the face taken, or to
      // retry a failed join that the chart's next growth beside the face retries anyway.
      if (c == w.pending_chart[nb] && key >= w.pending[nb]) continue;
      if (key < w.pending[nb]) {
        w.pending[nb] = key;
        w.pending_chart[nb] = c;
      }
      w.heap.push({key, nb, c});
    }
  }

  // The queue popped until empty: each face still unassigned joins the chart it was queued for where the
  // topology constraint allows, else is recorded in w.failed.
  void drain() {
    auto across = [&](uint32_t h) { return face_chart[g.neighbour[h]]; };
    auto any_around = [&](uint32_t v, auto&& fn) {
      const uint32_t vc = w.vertex_chart[v];
      if (vc != kMixed) return vc != kUnassigned && fn(vc);
      for (uint32_t i = g.vertex_face_offsets[v]; i < g.vertex_face_offsets[v + 1]; ++i)
        if (fn(face_chart[g.vertex_faces[i]])) return true;
      return false;
    };
    while (!w.heap.empty()) {
      HeapEntry e = w.heap.pop();
      if (face_chart[e.face] != kUnassigned) continue;
      if (!joinRule(mesh, e.face, e.chart, across, any_around)) {
        w.failed.push_back(e.face);
        w.pending[e.face] = std::numeric_limits<double>::infinity();
        continue;
      }
      join(e.face, e.chart, e.key);
    }
  }

  // The next new seed while faces are unassigned: the first unassigned face in failure order, else the
  // smallest unassigned face. The cursors only advance across calls.
  uint32_t nextSeed(size_t& next_failed, uint32_t& next_free) const {
    while (next_failed < w.failed.size() && face_chart[w.failed[next_failed]] != kUnassigned) ++next_failed;
    if (next_failed < w.failed.size()) return w.failed[next_failed];
    while (face_chart[next_free] != kUnassigned) ++next_free;
    return next_free;
  }
};

// §4.1 phase 1, chart growth: all charts grow at once by Dijkstra on the dual graph with edge cost
// (λ − N_C·N_F')·|P_F' − P_F|, N_C updated as faces join. N_C is the area-weighted average of the unit normals of
// the chart's faces, not renormalized (§4.1: "the average normal of all faces already in the cluster"): its
// length falls below 1 as a chart curves, so a curved chart pays for growth even along its mean direction and
// stays compact, and compact charts pack better. A negative cost
// (λ < 1, or N_C·N_F' rounding above 1) counts as 0, which keeps the search a Dijkstra search. A face that no
// chart can take under the topology constraint (the first such in failure order), or the smallest face of a
// component without a seed, becomes a new seed appended to `seeds`, until every face has a chart.
// fixed (optional, per face): the chart (an index into seeds) a face keeps, or kUnassigned for the faces to
// grow over; fixed faces are taken from the start and their charts do not grow.
void growCharts(const Mesh& mesh, const DualGraph& g, double lambda, std::vector<uint32_t>& seeds, Work& w,
                const std::vector<uint32_t>* fixed = nullptr) {
  const uint32_t nf = static_cast<uint32_t>(mesh.faces.size());
  resetGrowth(g, nf, seeds.size(), w);
  Growth growth{mesh, g, lambda, w, w.face_chart.data()};
  std::vector<uint8_t> grows(seeds.size(), 1);
  if (fixed)
    for (uint32_t f = 0; f < nf; ++f) {
      const uint32_t c = (*fixed)[f];
      if (c == kUnassigned || c >= seeds.size()) continue;
      growth.take(f, c);
      grows[c] = 0;
    }
  for (uint32_t c = 0; c < seeds.size(); ++c)
    if (grows[c]) growth.join(seeds[c], c, 0.0);
  size_t next_failed = 0;
  uint32_t next_free = 0;
  for (;;) {
    growth.drain();
    if (w.order.size() == nf) break;
    const uint32_t s = growth.nextSeed(next_failed, next_free);
    seeds.push_back(s);
    w.normal_sum.push_back(Vec3{});
    w.area_sum.push_back(0.0);
    w.chart_normal.push_back(Vec3{});
    growth.join(s, static_cast<uint32_t>(seeds.size() - 1), 0.0);
  }
}

// face_chart has the sentinel entry face_chart[g.faces] = kOutside.
bool isChartBoundary(const DualGraph& g, const uint32_t* face_chart, uint32_t h) {
  return face_chart[g.neighbour[h]] != face_chart[h / 3];
}

// §4.1 phase 2, seed computation: Dijkstra with cost |P_F' − P_F| inside each chart from all faces next to
// the chart's boundary (mesh boundary included); the last face reached becomes the chart's seed. Charts are
// searched one at a time (they do not interact), and a chart whose face set is the previous round's keeps
// the seed it got then. A chart without boundary faces (impossible under the topology constraint) keeps its
// seed.
void computeSeeds(const DualGraph& g, const std::vector<uint32_t>& seeds, Work& w, std::vector<uint32_t>& out) {
  const uint32_t nf = g.faces;
  const uint32_t nc = static_cast<uint32_t>(seeds.size());
  const uint32_t* face_chart = w.face_chart.data();
  out = seeds;
  if (w.previous_chart.empty()) {
    w.dirty.assign(nc, 1);
  } else {
    w.dirty.assign(nc, 0);
    for (uint32_t c = static_cast<uint32_t>(w.previous_seed.size()); c < nc; ++c) w.dirty[c] = 1;
    for (uint32_t f = 0; f < nf; ++f) {
      if (w.previous_chart[f] != face_chart[f]) {
        w.dirty[w.previous_chart[f]] = 1;
        w.dirty[face_chart[f]] = 1;
      }
    }
  }
  w.chart_offsets.assign(nc + 1, 0);
  for (uint32_t f = 0; f < nf; ++f) w.chart_offsets[face_chart[f] + 1] += w.dirty[face_chart[f]];
  for (uint32_t c = 0; c < nc; ++c) w.chart_offsets[c + 1] += w.chart_offsets[c];
  w.chart_faces.resize(w.chart_offsets[nc]);
  w.cursor.assign(w.chart_offsets.begin(), w.chart_offsets.end() - 1);
  for (uint32_t f = 0; f < nf; ++f)
    if (w.dirty[face_chart[f]]) w.chart_faces[w.cursor[face_chart[f]]++] = f;
  w.dist.resize(nf);
  w.done.resize(nf);
  for (uint32_t c = 0; c < nc; ++c) {
    if (!w.dirty[c]) {
      out[c] = w.previous_seed[c];
      continue;
    }
    const uint32_t* faces = w.chart_faces.data() + w.chart_offsets[c];
    const uint32_t count = w.chart_offsets[c + 1] - w.chart_offsets[c];
    w.heap.clear();
    for (uint32_t i = 0; i < count; ++i) {
      const uint32_t f = faces[i];
      w.done[f] = 0;
      w.dist[f] = std::numeric_limits<double>::infinity();
      if (isChartBoundary(g, face_chart, 3 * f) || isChartBoundary(g, face_chart, 3 * f + 1) ||
          isChartBoundary(g, face_chart, 3 * f + 2)) {
        w.dist[f] = 0;
        w.heap.push({0.0, f, c});
      }
    }
    while (!w.heap.empty()) {
      HeapEntry e = w.heap.pop();
      if (w.done[e.face]) continue;
      w.done[e.face] = 1;
      out[c] = e.face;
      for (uint32_t h = 3 * e.face; h < 3 * e.face + 3; ++h) {
        uint32_t nb = g.neighbour[h];
        if (face_chart[nb] != c || w.done[nb]) continue;
        double d = e.key + g.length[h];
        if (d < w.dist[nb]) {
          w.dist[nb] = d;
          w.heap.push({d, nb, c});
        }
      }
    }
  }
  w.previous_seed = out;
  w.previous_chart.assign(w.face_chart.begin(), w.face_chart.begin() + nf);
}

uint64_t splitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The next chart-boundary halfedge of the chart after boundary halfedge h (counter-clockwise around the
// chart): rotate about to(h) through the chart's faces. Terminates on disk charts.
uint32_t nextBoundary(const DualGraph& g, const Topology& topology, const uint32_t* face_chart, uint32_t h) {
  uint32_t n = Topology::next(h);
  while (!isChartBoundary(g, face_chart, n)) n = Topology::next(topology.twin[n]);
  return n;
}

// Boundary clean-up after phase 1 (beyond the paper; Sander et al. 2001 straighten boundaries too): a face
// sharing two edges with one other chart B moves to B when both charts stay disks, until no face does. Each
// move puts one boundary edge in place of two (never longer: the triangle inequality), so it ends. It
// removes the one-face-wide teeth where two growth fronts met: narrower than a sample, a tooth runs along
// one cut-path twice, zippering (§4.5) collapses it into a point and the triangles around the point span
// several sample spacings.
// Seeds and fixed faces (fixed[f] != kUnassigned) stay, and no face joins a fixed chart. face_chart has the
// sentinel entry face_chart[g.faces] = kOutside. Returns the faces moved.
size_t smoothChartBoundaries(const Mesh& mesh, const Topology& topology, const DualGraph& g,
                             const std::vector<uint32_t>& seeds, const std::vector<uint32_t>* fixed,
                             std::vector<uint32_t>& face_chart) {
  const uint32_t nf = g.faces;
  std::vector<uint8_t> is_seed(nf, 0), fixed_chart(seeds.size(), 0);
  for (uint32_t s : seeds)
    if (s < nf) is_seed[s] = 1;
  if (fixed)
    for (uint32_t f = 0; f < nf; ++f)
      if ((*fixed)[f] < seeds.size()) fixed_chart[(*fixed)[f]] = 1;
  std::vector<uint32_t> queue(nf);
  for (uint32_t f = 0; f < nf; ++f) queue[f] = f;
  std::vector<uint8_t> queued(nf, 1);
  size_t moved = 0;
  for (size_t head = 0; head < queue.size(); ++head) {
    const uint32_t f = queue[head];
    queued[f] = 0;
    const uint32_t a = face_chart[f];
    if (is_seed[f] || (fixed && (*fixed)[f] != kUnassigned)) continue;
    const uint32_t n[3] = {face_chart[g.neighbour[3 * f]], face_chart[g.neighbour[3 * f + 1]],
                           face_chart[g.neighbour[3 * f + 2]]};
    // k: the edge f keeps with its own chart; the other two lie on one chart b.
    int k = -1;
    for (int e = 0; e < 3; ++e)
      if (n[e] == a && n[(e + 1) % 3] == n[(e + 2) % 3] && n[(e + 1) % 3] != a) k = e;
    if (k < 0) continue;
    const uint32_t b = n[(k + 1) % 3];
    if (b >= seeds.size() || fixed_chart[b]) continue;
    // A \ f stays a disk iff the vertex opposite edge k touches no other face of A (canJoinChart's rule
    // for putting f back); B u f is a disk (two shared edges).
    const uint32_t opposite = mesh.faces[f][(k + 2) % 3];
    bool touches = false;
    for (uint32_t i = topology.vertex_offsets[opposite]; i < topology.vertex_offsets[opposite + 1] && !touches; ++i) {
      const uint32_t t = Topology::face(topology.vertex_halfedges[i]);
      touches = t != f && face_chart[t] == a;
    }
    if (touches) continue;
    face_chart[f] = b;
    ++moved;
    for (int e = 0; e < 3; ++e) {
      const uint32_t t = g.neighbour[3 * f + e];
      if (t < nf && !queued[t]) {
        queued[t] = 1;
        queue.push_back(t);
      }
    }
  }
  return moved;
}

// Per chart: its faces (ascending), area, and Σ area·N_F into normal_sum. face_chart: per face, a chart below
// charts.size().
void collectChartFaces(const DualGraph& g, uint32_t nf, const uint32_t* face_chart, std::vector<Chart>& charts,
                       std::vector<Vec3>& normal_sum) {
  for (uint32_t f = 0; f < nf; ++f) {
    Chart& c = charts[face_chart[f]];
    c.faces.push_back(f);
    c.area += g.area[f];
    normal_sum[face_chart[f]] += g.normal[f] * g.area[f];
  }
}

// Chart c's normal, planarity, boundary loop (from its smallest vertex, counter-clockwise; its halfedges into
// loop_halfedges) and compactness, from its faces, area and normal_sum.
void describeChart(const Mesh& mesh, const Topology& topology, const DualGraph& g, const uint32_t* face_chart,
                   const Vec3& normal_sum, Chart& c, std::vector<uint32_t>& loop_halfedges) {
  c.normal = normalize(normal_sum);
  double planarity = 0;
  uint32_t start = kNone;
  size_t boundary_halfedges = 0;
  for (uint32_t f : c.faces) {
    planarity += g.area[f] * (1.0 - dot(c.normal, g.normal[f]));
    for (uint32_t h = 3 * f; h < 3 * f + 3; ++h) {
      if (!isChartBoundary(g, face_chart, h)) continue;
      ++boundary_halfedges;
      if (start == kNone || Topology::from(mesh, h) < Topology::from(mesh, start)) start = h;
    }
  }
  c.planarity = c.area > 0 ? planarity / c.area : 0.0;
  double perimeter = 0;
  if (start != kNone) {
    uint32_t h = start;
    do {
      c.boundary.push_back(Topology::from(mesh, h));
      loop_halfedges.push_back(h);
      perimeter += length(mesh.positions[Topology::to(mesh, h)] - mesh.positions[Topology::from(mesh, h)]);
      h = nextBoundary(g, topology, face_chart, h);
    } while (h != start && c.boundary.size() <= boundary_halfedges);
    assert(h == start && c.boundary.size() == boundary_halfedges);
  }
  c.compactness = c.area > 0 ? perimeter * perimeter / (4.0 * std::numbers::pi * c.area) : 0.0;
}

// The side of halfedge h other than its own face's chart: the chart across it, CutPath::kNoChart across the
// mesh boundary.
uint32_t sideAcross(const DualGraph& g, const uint32_t* face_chart, uint32_t h) {
  uint32_t c = face_chart[g.neighbour[h]];
  return c == kOutside ? CutPath::kNoChart : c;
}

// Per vertex, whether it is a cut-node: where its cut edges (edges with different sides, mesh boundary as a
// side) are not two edges between the same pair of sides; plus the front (smallest id) of every boundary loop
// that would otherwise have none.
std::vector<uint8_t> findCutNodes(const Mesh& mesh, const Topology& topology, const DualGraph& g,
                                  const uint32_t* face_chart, const std::vector<Chart>& charts) {
  const size_t nv = mesh.positions.size();
  const uint32_t nf = static_cast<uint32_t>(mesh.faces.size());
  auto pairKey = [&](uint32_t h) {
    uint64_t a = face_chart[h / 3], b = sideAcross(g, face_chart, h);
    return a < b ? (a << 32 | b) : (b << 32 | a);
  };
  std::vector<uint32_t> degree(nv, 0);
  std::vector<uint64_t> first_pair(nv, 0);
  std::vector<uint8_t> is_node(nv, 0);
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    if (!isChartBoundary(g, face_chart, h)) continue;
    uint32_t t = topology.twin[h];
    if (t != kNone && t < h) continue;
    uint64_t key = pairKey(h);
    for (uint32_t v : {Topology::from(mesh, h), Topology::to(mesh, h)}) {
      if (degree[v]++ == 0)
        first_pair[v] = key;
      else if (first_pair[v] != key)
        is_node[v] = 1;
    }
  }
  for (size_t v = 0; v < nv; ++v)
    if (degree[v] > 2 || degree[v] == 1) is_node[v] = 1;
  for (const Chart& c : charts) {
    bool has_node = false;
    for (uint32_t v : c.boundary) has_node = has_node || is_node[v];
    if (!has_node && !c.boundary.empty()) is_node[c.boundary.front()] = 1;  // front is the loop's smallest id
  }
  return is_node;
}

// The cut-nodes in vertex order into cut_nodes; per vertex, its index there (kNone for other vertices).
std::vector<uint32_t> numberCutNodes(const std::vector<uint8_t>& is_node, std::vector<uint32_t>& cut_nodes) {
  const size_t nv = is_node.size();
  std::vector<uint32_t> node_index(nv, kNone);
  cut_nodes.clear();
  for (uint32_t v = 0; v < nv; ++v) {
    if (!is_node[v]) continue;
    node_index[v] = static_cast<uint32_t>(cut_nodes.size());
    cut_nodes.push_back(v);
  }
  return node_index;
}

// Cut-paths: each chart's loop split at its cut-nodes; a run between charts A < B is emitted from A's
// loop (left = A), a run on the mesh boundary from its only chart.
void traceCutPaths(const DualGraph& g, const uint32_t* face_chart, const std::vector<uint8_t>& is_node,
                   const std::vector<uint32_t>& node_index, const std::vector<std::vector<uint32_t>>& loop_halfedges,
                   Charts& out) {
  const uint32_t nc = static_cast<uint32_t>(out.charts.size());
  out.cut_paths.clear();
  for (uint32_t ci = 0; ci < nc; ++ci) {
    const std::vector<uint32_t>& b = out.charts[ci].boundary;
    const std::vector<uint32_t>& hs = loop_halfedges[ci];
    const size_t n = b.size();
    size_t i0 = 0;
    while (i0 < n && !is_node[b[i0]]) ++i0;
    if (i0 == n) continue;
    CutPath path;
    for (size_t s = 0; s < n; ++s) {
      size_t i = (i0 + s) % n;
      if (is_node[b[i]]) {
        path.vertices.assign(1, b[i]);
        path.left = ci;
        path.right = sideAcross(g, face_chart, hs[i]);
        path.start_node = node_index[b[i]];
      }
      uint32_t to = b[(i + 1) % n];
      path.vertices.push_back(to);
      if (is_node[to]) {
        path.end_node = node_index[to];
        if (path.right == CutPath::kNoChart || ci < path.right) out.cut_paths.push_back(path);
      }
    }
  }
}

// Per chart: faces, boundary loop, area, normal, planarity, compactness; then cut-nodes and cut-paths.
void describeCharts(const Mesh& mesh, const Topology& topology, const DualGraph& g, const std::vector<uint32_t>& seeds,
                    Charts& out) {
  const uint32_t nf = static_cast<uint32_t>(mesh.faces.size());
  const uint32_t nc = static_cast<uint32_t>(seeds.size());
  const uint32_t* face_chart = out.face_chart.data();
  out.charts.assign(nc, Chart{});
  std::vector<Vec3> normal_sum(nc);
  collectChartFaces(g, nf, face_chart, out.charts, normal_sum);
  // Boundary loops, each starting at its smallest vertex; loop_halfedges[c] parallels charts[c].boundary.
  std::vector<std::vector<uint32_t>> loop_halfedges(nc);
  for (uint32_t ci = 0; ci < nc; ++ci) {
    out.charts[ci].seed_face = seeds[ci];
    describeChart(mesh, topology, g, face_chart, normal_sum[ci], out.charts[ci], loop_halfedges[ci]);
  }
  const std::vector<uint8_t> is_node = findCutNodes(mesh, topology, g, face_chart, out.charts);
  const std::vector<uint32_t> node_index = numberCutNodes(is_node, out.cut_nodes);
  traceCutPaths(g, face_chart, is_node, node_index, loop_halfedges, out);
}

// ---- validateCharts' checks. Each returns the problem it found, empty when none. ----

// The charts on the two sides of a halfedge, from the topology's twins.
struct ChartSides {
  const Topology& topology;
  const std::vector<uint32_t>& face_chart;
  // The chart across h, kUnassigned across the mesh boundary.
  uint32_t sideOf(uint32_t h) const {
    uint32_t t = topology.twin[h];
    return t == kNone ? kUnassigned : face_chart[Topology::face(t)];
  }
  // Whether h lies on its chart's boundary (the mesh boundary included).
  bool isCut(uint32_t h) const { return sideOf(h) != face_chart[h / 3]; }
};

// face_chart and the topology match the mesh; every face has a valid chart.
std::string checkFaceCharts(const Mesh& mesh, const Topology& topology, const Charts& charts) {
  const size_t nf = mesh.faces.size();
  const size_t nc = charts.charts.size();
  if (charts.face_chart.size() != nf)
    return "face_chart has " + std::to_string(charts.face_chart.size()) + " entries for " + std::to_string(nf) +
           " faces";
  if (topology.twin.size() != 3 * nf) return "topology does not match the mesh";
  for (size_t f = 0; f < nf; ++f)
    if (charts.face_chart[f] >= nc) return "face " + std::to_string(f) + " has no valid chart";
  return {};
}

// Buffers of the per-chart checks, stamped with the chart id so that no chart clears them.
struct DiskCheck {
  std::vector<uint32_t> vertex_stamp, out_halfedge, face_seen;
  std::vector<uint32_t> stack;
};

// Chart ci's face list: not empty, ascending, each face of chart ci.
std::string checkChartFaces(const Charts& charts, uint32_t ci, size_t nf, const std::string& name) {
  const Chart& c = charts.charts[ci];
  if (c.faces.empty()) return name + " is empty";
  for (size_t i = 0; i < c.faces.size(); ++i) {
    uint32_t f = c.faces[i];
    if (f >= nf || charts.face_chart[f] != ci) return name + " lists face " + std::to_string(f) + " of another chart";
    if (i > 0 && c.faces[i - 1] >= f) return name + " faces are not ascending";
  }
  return {};
}

// Chart ci (its face list checked) connected through edges.
std::string checkChartConnected(const Topology& topology, const Charts& charts, uint32_t ci, const std::string& name,
                                DiskCheck& d) {
  const Chart& c = charts.charts[ci];
  size_t reached = 0;
  d.stack.assign(1, c.faces.front());
  d.face_seen[c.faces.front()] = ci;
  while (!d.stack.empty()) {
    uint32_t f = d.stack.back();
    d.stack.pop_back();
    ++reached;
    for (uint32_t h = 3 * f; h < 3 * f + 3; ++h) {
      uint32_t t = topology.twin[h];
      if (t == kNone) continue;
      uint32_t nb = Topology::face(t);
      if (charts.face_chart[nb] == ci && d.face_seen[nb] != ci) {
        d.face_seen[nb] = ci;
        d.stack.push_back(nb);
      }
    }
  }
  if (reached != c.faces.size()) return name + " is not connected";
  return {};
}

// Chart ci (connected) a disk: χ = V − E + F = 1, one outgoing boundary halfedge per boundary vertex (no
// pinch), one boundary loop, which c.boundary is, counter-clockwise.
std::string checkChartDisk(const Mesh& mesh, const ChartSides& sides, const Charts& charts, uint32_t ci,
                           const std::string& name, DiskCheck& d) {
  const Chart& c = charts.charts[ci];
  const size_t nv = mesh.positions.size();
  size_t vertices = 0, boundary = 0;
  for (uint32_t f : c.faces) {
    for (int k = 0; k < 3; ++k) {
      uint32_t v = mesh.faces[f][k];
      if (d.vertex_stamp[v] != ci) {
        d.vertex_stamp[v] = ci;
        d.out_halfedge[v] = kNone;
        ++vertices;
      }
    }
  }
  for (uint32_t f : c.faces) {
    for (uint32_t h = 3 * f; h < 3 * f + 3; ++h) {
      if (!sides.isCut(h)) continue;
      ++boundary;
      uint32_t v = Topology::from(mesh, h);
      if (d.out_halfedge[v] != kNone) return name + " is pinched at vertex " + std::to_string(v);
      d.out_halfedge[v] = h;
    }
  }
  const long edges = static_cast<long>((3 * c.faces.size() + boundary) / 2);
  const long chi = static_cast<long>(vertices) - edges + static_cast<long>(c.faces.size());
  if (chi != 1) return name + " has Euler characteristic " + std::to_string(chi);
  if (boundary == 0) return name + " is closed";
  size_t loop = 0;
  if (c.boundary.size() != boundary)
    return name + " boundary loop has " + std::to_string(c.boundary.size()) + " vertices for " +
           std::to_string(boundary) + " boundary edges";
  for (size_t i = 0; i < c.boundary.size(); ++i) {
    uint32_t v = c.boundary[i], next = c.boundary[(i + 1) % c.boundary.size()];
    if (v >= nv || d.vertex_stamp[v] != ci || d.out_halfedge[v] == kNone ||
        Topology::to(mesh, d.out_halfedge[v]) != next)
      return name + " boundary loop is not its counter-clockwise boundary at position " + std::to_string(i);
    d.out_halfedge[v] = kNone;  // each boundary vertex visited once: the loop is the whole boundary
    ++loop;
  }
  if (loop != boundary) return name + " has more than one boundary loop";
  return {};
}

// Every chart listed with its own faces, connected and a disk; the charts list every face once.
std::string checkChartDisks(const Mesh& mesh, const Topology& topology, const ChartSides& sides, const Charts& charts) {
  const size_t nf = mesh.faces.size(), nv = mesh.positions.size();
  const size_t nc = charts.charts.size();
  size_t total = 0;
  DiskCheck d{std::vector<uint32_t>(nv, kNone), std::vector<uint32_t>(nv, kNone), std::vector<uint32_t>(nf, kNone), {}};
  for (uint32_t ci = 0; ci < nc; ++ci) {
    const std::string name = "chart " + std::to_string(ci);
    std::string problem = checkChartFaces(charts, ci, nf, name);
    if (problem.empty()) problem = checkChartConnected(topology, charts, ci, name, d);
    if (problem.empty()) problem = checkChartDisk(mesh, sides, charts, ci, name, d);
    if (!problem.empty()) return problem;
    total += charts.charts[ci].faces.size();
  }
  if (total != nf) return "charts list " + std::to_string(total) + " faces for " + std::to_string(nf);
  return {};
}

// The cut-nodes are vertices (marked in is_node), and every vertex that joins more than two chart-boundary
// edges is one.
std::string checkCutNodes(const Mesh& mesh, const Topology& topology, const ChartSides& sides, const Charts& charts,
                          std::vector<uint8_t>& is_node) {
  const size_t nf = mesh.faces.size(), nv = mesh.positions.size();
  is_node.assign(nv, 0);
  for (uint32_t v : charts.cut_nodes) {
    if (v >= nv) return "cut-node " + std::to_string(v) + " is not a vertex";
    is_node[v] = 1;
  }
  std::vector<uint32_t> degree(nv, 0);
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    uint32_t t = topology.twin[h];
    if (!sides.isCut(h) || (t != kNone && t < h)) continue;
    ++degree[Topology::from(mesh, h)];
    ++degree[Topology::to(mesh, h)];
  }
  for (uint32_t v = 0; v < nv; ++v)
    if (degree[v] > 2 && !is_node[v])
      return "vertex " + std::to_string(v) + " joins " + std::to_string(degree[v]) +
             " chart-boundary edges but is no cut-node";
  return {};
}

// Cut-path pi: valid charts, ends at its cut-nodes and passes through none, each edge a halfedge of its left
// chart separating it from its right one and covered by no other cut-path (covered: per edge, its smaller
// halfedge).
std::string checkCutPath(const Mesh& mesh, const Topology& topology, const ChartSides& sides, const Charts& charts,
                         const std::vector<uint8_t>& is_node, size_t pi, std::vector<uint8_t>& covered) {
  const size_t nv = mesh.positions.size();
  const size_t nc = charts.charts.size();
  const CutPath& p = charts.cut_paths[pi];
  const std::string name = "cut-path " + std::to_string(pi);
  if (p.vertices.size() < 2) return name + " has fewer than 2 vertices";
  if (p.left >= nc || (p.right != CutPath::kNoChart && p.right >= nc) || p.left == p.right)
    return name + " names invalid charts";
  if (p.start_node >= charts.cut_nodes.size() || p.end_node >= charts.cut_nodes.size() ||
      charts.cut_nodes[p.start_node] != p.vertices.front() || charts.cut_nodes[p.end_node] != p.vertices.back())
    return name + " does not end at its cut-nodes";
  for (size_t i = 1; i + 1 < p.vertices.size(); ++i)
    if (p.vertices[i] < nv && is_node[p.vertices[i]]) return name + " passes through a cut-node";
  for (size_t i = 0; i + 1 < p.vertices.size(); ++i) {
    uint32_t u = p.vertices[i], v = p.vertices[i + 1];
    if (u >= nv || v >= nv) return name + " names a vertex out of range";
    uint32_t found = kNone;
    for (uint32_t j = topology.vertex_offsets[u]; j < topology.vertex_offsets[u + 1]; ++j) {
      uint32_t h = topology.vertex_halfedges[j];
      if (Topology::to(mesh, h) == v && charts.face_chart[h / 3] == p.left) found = h;
    }
    if (found == kNone) return name + " edge " + std::to_string(i) + " is not a halfedge of its left chart";
    if (sides.sideOf(found) != p.right) return name + " edge " + std::to_string(i) + " does not separate its charts";
    uint32_t t = topology.twin[found];
    uint32_t key = t == kNone ? found : std::min(found, t);
    if (covered[key]++) return name + " covers an edge another cut-path covers";
  }
  return {};
}

// Every chart-boundary edge lies on a cut-path (covered: per edge, its smaller halfedge).
std::string checkCutCoverage(const Mesh& mesh, const Topology& topology, const ChartSides& sides,
                             const std::vector<uint8_t>& covered) {
  const size_t nf = mesh.faces.size();
  for (uint32_t h = 0; h < 3 * nf; ++h) {
    uint32_t t = topology.twin[h];
    if (!sides.isCut(h) || (t != kNone && t < h)) continue;
    if (!covered[h])
      return "chart-boundary edge " + std::to_string(Topology::from(mesh, h)) + "-" +
             std::to_string(Topology::to(mesh, h)) + " lies on no cut-path";
  }
  return {};
}

}  // namespace

bool canJoinChart(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& face_chart, uint32_t face,
                  uint32_t chart) {
  if (face >= mesh.faces.size() || face_chart.size() != mesh.faces.size() || face_chart[face] == chart) return false;
  auto across = [&](uint32_t h) {
    uint32_t t = topology.twin[h];
    return t == kNone ? kOutside : face_chart[Topology::face(t)];
  };
  auto any_around = [&](uint32_t v, auto&& fn) {
    for (uint32_t i = topology.vertex_offsets[v]; i < topology.vertex_offsets[v + 1]; ++i)
      if (fn(face_chart[Topology::face(topology.vertex_halfedges[i])])) return true;
    return false;
  };
  return joinRule(mesh, face, chart, across, any_around);
}

Charts chartify(const Mesh& mesh, const Topology& topology, const ChartifyOptions& options, Progress& progress) {
  Charts out;
  const uint32_t nf = static_cast<uint32_t>(mesh.faces.size());
  if (nf == 0) {
    out.converged = true;
    return out;
  }
  assert(topology.twin.size() == 3 * size_t{nf});
  progress.stage("chartify");
  const DualGraph g = makeDualGraph(mesh, topology);
  const size_t requested = std::clamp<size_t>(static_cast<size_t>(std::max(1, options.charts)), 1, nf);
  uint64_t rng = options.seed;
  std::vector<uint32_t> seeds{static_cast<uint32_t>(splitMix64(rng) % nf)};
  std::vector<uint32_t> new_seeds, sorted_grown, sorted_new;
  std::vector<std::vector<uint32_t>> history;  // sorted seed sets of earlier rounds (§4.1 cycle detection)
  Work w;
  bool bootstrapping = true;
  const double rounds_expected = static_cast<double>(requested) + std::max(1, options.max_iterations);
  for (int round = 0;; ++round) {
    progress.update(std::min(1.0, round / rounds_expected));
    growCharts(mesh, g, options.lambda, seeds, w);
    computeSeeds(g, seeds, w, new_seeds);
    if (bootstrapping && seeds.size() < requested) {
      // §4.1 bootstrapping: the last face phase 1 assigned (and not a seed) becomes a new seed.
      w.is_seed.assign(nf, 0);
      for (uint32_t s : new_seeds) w.is_seed[s] = 1;
      uint32_t added = kNone;
      for (size_t i = w.order.size(); i-- > 0;) {
        if (!w.is_seed[w.order[i]]) {
          added = w.order[i];
          break;
        }
      }
      if (progress.cancelled()) {
        out.cancelled = true;
        break;
      }
      if (added != kNone) {
        new_seeds.push_back(added);
        ++out.bootstrap_iterations;
        seeds = new_seeds;
        continue;
      }
    }
    bootstrapping = false;
    ++out.iterations;
    sorted_grown = seeds;
    sorted_new = new_seeds;
    std::sort(sorted_grown.begin(), sorted_grown.end());
    std::sort(sorted_new.begin(), sorted_new.end());
    if (sorted_new == sorted_grown) {
      out.converged = true;
      break;
    }
    if (std::find(history.begin(), history.end(), sorted_new) != history.end()) {
      out.cycled = true;
      break;
    }
    if (out.iterations >= options.max_iterations) {
      out.capped = true;
      break;
    }
    if (progress.cancelled()) {
      out.cancelled = true;
      break;
    }
    history.push_back(sorted_grown);
    seeds = new_seeds;
  }
  // The partition of the last phase 1, grown from `seeds`.
  out.face_chart = std::move(w.face_chart);  // with the sentinel entry until described
  if (options.smooth_boundaries)
    out.smoothed_faces = smoothChartBoundaries(mesh, topology, g, seeds, nullptr, out.face_chart);
  describeCharts(mesh, topology, g, seeds, out);
  out.face_chart.resize(nf);
  progress.update(1.0);
  return out;
}

Charts growChartsFromSeeds(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& seeds,
                           const ChartifyOptions& options) {
  return regrowCharts(mesh, topology, seeds, {}, options);
}

Charts regrowCharts(const Mesh& mesh, const Topology& topology, const std::vector<uint32_t>& seeds,
                    const std::vector<uint32_t>& fixed_chart, const ChartifyOptions& options) {
  Charts out;
  const uint32_t nf = static_cast<uint32_t>(mesh.faces.size());
  assert(topology.twin.size() == 3 * size_t{nf});
  const bool fixing = fixed_chart.size() == nf && nf > 0;
  std::vector<uint32_t> grown;
  std::vector<uint32_t> fixed;  // per face: its chart's index in `grown`, or kUnassigned
  if (fixing) {
    // The seeds keep their order (and so the kept charts their ids); a kept chart's seed must be one of its faces.
    grown = seeds;
    fixed.assign(nf, kUnassigned);
    for (uint32_t f = 0; f < nf; ++f)
      if (fixed_chart[f] != CutPath::kNoChart) {
        if (fixed_chart[f] >= seeds.size() || seeds[fixed_chart[f]] >= nf ||
            fixed_chart[seeds[fixed_chart[f]]] != fixed_chart[f])
          return growChartsFromSeeds(mesh, topology, seeds, options);
        fixed[f] = fixed_chart[f];
      }
    std::vector<uint8_t> taken(nf, 0);
    for (uint32_t c = 0; c < seeds.size(); ++c) {
      if (seeds[c] >= nf || taken[seeds[c]] ||
          (fixed_chart[seeds[c]] != CutPath::kNoChart && fixed_chart[seeds[c]] != c))
        return growChartsFromSeeds(mesh, topology, seeds, options);
      taken[seeds[c]] = 1;
    }
  } else {
    std::vector<uint8_t> taken(nf, 0);
    for (uint32_t s : seeds) {
      if (s < nf && !taken[s]) grown.push_back(s);
      if (s < nf) taken[s] = 1;
    }
  }
  if (nf == 0) return out;
  const DualGraph g = makeDualGraph(mesh, topology);
  Work w;
  growCharts(mesh, g, options.lambda, grown, w, fixing ? &fixed : nullptr);
  out.face_chart = std::move(w.face_chart);
  if (options.smooth_boundaries)
    out.smoothed_faces = smoothChartBoundaries(mesh, topology, g, grown, fixing ? &fixed : nullptr, out.face_chart);
  describeCharts(mesh, topology, g, grown, out);
  out.face_chart.resize(nf);
  return out;
}

ChartifyMetrics measureCharts(const Charts& charts) {
  ChartifyMetrics m;
  m.charts = charts.charts.size();
  m.iterations = charts.iterations;
  m.bootstrap_iterations = charts.bootstrap_iterations;
  m.converged = charts.converged;
  m.cycled = charts.cycled;
  m.capped = charts.capped;
  m.cut_nodes = charts.cut_nodes.size();
  m.cut_paths = charts.cut_paths.size();
  m.smoothed_faces = charts.smoothed_faces;
  double area = 0, planarity = 0, compactness = 0;
  for (const Chart& c : charts.charts) {
    area += c.area;
    planarity += c.planarity * c.area;
    compactness += c.compactness;
    m.max_compactness = std::max(m.max_compactness, c.compactness);
    m.min_faces = m.min_faces == 0 ? c.faces.size() : std::min(m.min_faces, c.faces.size());
    m.max_faces = std::max(m.max_faces, c.faces.size());
  }
  m.mean_planarity = area > 0 ? planarity / area : 0.0;
  m.mean_compactness = m.charts > 0 ? compactness / static_cast<double>(m.charts) : 0.0;
  return m;
}

bool validateCharts(const Mesh& mesh, const Topology& topology, const Charts& charts, std::string* why) {
  auto fail = [&](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (std::string problem = checkFaceCharts(mesh, topology, charts); !problem.empty()) return fail(problem);
  const ChartSides sides{topology, charts.face_chart};
  if (std::string problem = checkChartDisks(mesh, topology, sides, charts); !problem.empty()) return fail(problem);
  std::vector<uint8_t> is_node;
  if (std::string problem = checkCutNodes(mesh, topology, sides, charts, is_node); !problem.empty())
    return fail(problem);
  std::vector<uint8_t> covered(3 * mesh.faces.size(), 0);
  for (size_t pi = 0; pi < charts.cut_paths.size(); ++pi)
    if (std::string problem = checkCutPath(mesh, topology, sides, charts, is_node, pi, covered); !problem.empty())
      return fail(problem);
  if (std::string problem = checkCutCoverage(mesh, topology, sides, covered); !problem.empty()) return fail(problem);
  return true;
}

}  // namespace mcgim
