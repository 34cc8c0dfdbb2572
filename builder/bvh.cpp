// Closest-point BVH: binned surface-area-heuristic build over triangle centroids, nearest-child-first
// traversal pruned by the squared box distance, and the closest point on a triangle by its Voronoi regions.
#include "bvh.h"

#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "parallel.h"

namespace mcgim {
namespace {

// Beyond this depth the build splits at the median, which bounds the traversal stack (kStack entries).
constexpr int kMaxSahDepth = 40;
constexpr int kStack = 128;

double boxArea(const Box3& b) {
  if (b.empty()) return 0;
  Vec3 e = b.extent();
  return e.x * e.y + e.y * e.z + e.z * e.x;
}

// Squared distance from p to the box [lo, hi] (0 inside).
double boxDistance2(Vec3 lo, Vec3 hi, Vec3 p) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({lo[k] - p[k], 0.0, p[k] - hi[k]});
    d2 += d * d;
  }
  return d2;
}
Vec3 triangleLow(Vec3 a, Vec3 b, Vec3 c) {
  return {std::min({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::min({a.z, b.z, c.z})};
}
Vec3 triangleHigh(Vec3 a, Vec3 b, Vec3 c) {
  return {std::max({a.x, b.x, c.x}), std::max({a.y, b.y, c.y}), std::max({a.z, b.z, c.z})};
}
double boxDistance2(const BvhNode& n, Vec3 p) { return boxDistance2(n.low(), n.high(), p); }

// Faces in a range from which build() builds its two subtrees side by side.
constexpr uint32_t kParallelSubtree = 1u << 15;

struct Builder {
  const BvhOptions& options;
  std::vector<uint32_t>& order;       // face indices, partitioned in place (subtrees: disjoint ranges)
  const std::vector<Vec3>& centroid;  // per face
  const std::vector<Box3>& bounds;    // per face
  std::vector<BvhNode> nodes;
  // Scratch of splitSah, sized once.
  std::vector<Box3> bin_box;
  std::vector<uint32_t> bin_count, right_count;
  std::vector<double> right_area;

  // sub's nodes appended (its inner nodes' child links moved by the offset); returns the index of its root.
  uint32_t append(const std::vector<BvhNode>& sub) {
    const uint32_t offset = uint32_t(nodes.size());
    for (BvhNode n : sub) {
      if (n.count == 0) n.first += offset;
      nodes.push_back(n);
    }
    return offset;
  }

  // The subtree of order[begin, end) in depth-first order from nodes.size() on (left child next, right child
  // at `first`). A large range builds its halves into arrays of their own, side by side, appended in the same
  // order: the same tree for any thread count.
  uint32_t build(uint32_t begin, uint32_t end, int depth) {
    uint32_t index = uint32_t(nodes.size());
    nodes.emplace_back();
    Box3 box, cbox;
    for (uint32_t i = begin; i < end; ++i) {
      const Box3& b = bounds[order[i]];
      box.add(b.lo);
      box.add(b.hi);
      cbox.add(centroid[order[i]]);
    }
    nodes[index].setBox(box);
    uint32_t count = end - begin;
    if (count <= uint32_t(std::max(1, options.max_leaf_triangles))) {
      nodes[index].first = begin;
      nodes[index].count = count;
      return index;
    }
    uint32_t mid = splitSah(begin, end, cbox, depth);
    if (mid == begin || mid == end) {
      // All centroids coincide on every axis (or depth limit): split the index range at its median, in
      // centroid order along the widest axis so the halves stay spatially compact.
      int axis = 0;
      Vec3 e = cbox.extent();
      if (e.y > e[axis]) axis = 1;
      if (e.z > e[axis]) axis = 2;
      mid = begin + count / 2;
      std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](uint32_t a, uint32_t b) {
        return centroid[a][axis] < centroid[b][axis] || (centroid[a][axis] == centroid[b][axis] && a < b);
      });
    }
    uint32_t right = 0;
    if (count >= kParallelSubtree) {
      Builder left_half{options, order, centroid, bounds, {}, {}, {}, {}, {}};
      Builder right_half{options, order, centroid, bounds, {}, {}, {}, {}, {}};
      tbb::parallel_invoke([&] { left_half.build(begin, mid, depth + 1); },
                           [&] { right_half.build(mid, end, depth + 1); });
      append(left_half.nodes);
      right = append(right_half.nodes);
    } else {
      build(begin, mid, depth + 1);
      right = build(mid, end, depth + 1);
    }
    nodes[index].first = right;
    nodes[index].count = 0;
    return index;
  }

  // Returns the partition point of the best SAH split, or begin when there is none.
  uint32_t splitSah(uint32_t begin, uint32_t end, const Box3& cbox, int depth) {
    if (depth > kMaxSahDepth) return begin;
    int bins = std::clamp(options.bins, 2, 64);
    double best_cost = std::numeric_limits<double>::infinity();
    int best_axis = -1, best_bin = 0;
    bin_box.resize(size_t(bins));
    bin_count.resize(size_t(bins));
    right_area.resize(size_t(bins));
    right_count.resize(size_t(bins));
    for (int axis = 0; axis < 3; ++axis) {
      double lo = cbox.lo[axis], extent = cbox.hi[axis] - cbox.lo[axis];
      if (!(extent > 0)) continue;
      std::fill(bin_box.begin(), bin_box.end(), Box3{});
      std::fill(bin_count.begin(), bin_count.end(), 0u);
      double scale = bins / extent;
      for (uint32_t i = begin; i < end; ++i) {
        uint32_t f = order[i];
        int b = std::min(bins - 1, int((centroid[f][axis] - lo) * scale));
        bin_box[size_t(b)].add(bounds[f].lo);
        bin_box[size_t(b)].add(bounds[f].hi);
        ++bin_count[size_t(b)];
      }
      Box3 acc;
      uint32_t n = 0;
      for (int b = bins - 1; b > 0; --b) {
        if (bin_count[size_t(b)]) {
          acc.add(bin_box[size_t(b)].lo);
          acc.add(bin_box[size_t(b)].hi);
        }
        n += bin_count[size_t(b)];
        right_area[size_t(b)] = boxArea(acc);
        right_count[size_t(b)] = n;
      }
      acc = Box3{};
      n = 0;
      for (int b = 0; b < bins - 1; ++b) {
        if (bin_count[size_t(b)]) {
          acc.add(bin_box[size_t(b)].lo);
          acc.add(bin_box[size_t(b)].hi);
        }
        n += bin_count[size_t(b)];
        uint32_t nr = right_count[size_t(b + 1)];
        if (n == 0 || nr == 0) continue;
        double cost = boxArea(acc) * n + right_area[size_t(b + 1)] * nr;
        if (cost < best_cost) {
          best_cost = cost;
          best_axis = axis;
          best_bin = b;
        }
      }
    }
    if (best_axis < 0) return begin;
    double lo = cbox.lo[best_axis], scale = bins / (cbox.hi[best_axis] - cbox.lo[best_axis]);
    auto it = std::partition(order.begin() + begin, order.begin() + end, [&](uint32_t f) {
      return std::min(bins - 1, int((centroid[f][best_axis] - lo) * scale)) <= best_bin;
    });
    return uint32_t(it - order.begin());
  }
};

}  // namespace

ClosestPoint closestPointOnTriangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  ClosestPoint r;
  auto done = [&](double u, double v) {
    r.u = u;
    r.v = v;
    r.point = a * (1 - u - v) + b * u + c * v;
    r.distance2 = length2(p - r.point);
    return r;
  };
  Vec3 ab = b - a, ac = c - a;
  // Degenerate (sin² of the angle at a below 1e-24, or a zero edge): the nearest of the three edges; the
  // Voronoi-region test below needs a proper triangle.
  if (!(length2(cross(ab, ac)) > 1e-24 * length2(ab) * length2(ac))) {
    auto onSegment = [&](Vec3 s, Vec3 t) {
      Vec3 st = t - s;
      double l2 = length2(st);
      return l2 > 0 ? std::clamp(dot(p - s, st) / l2, 0.0, 1.0) : 0.0;
    };
    double t_ab = onSegment(a, b), t_ac = onSegment(a, c), t_bc = onSegment(b, c);
    ClosestPoint best = done(t_ab, 0);
    ClosestPoint other = done(0, t_ac);
    if (other.distance2 < best.distance2) best = other;
    other = done(1 - t_bc, t_bc);
    if (other.distance2 < best.distance2) best = other;
    return best;
  }
  Vec3 ap = p - a;
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return done(0, 0);
  Vec3 bp = p - b;
  double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return done(1, 0);
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return done(d1 / (d1 - d3), 0);
  Vec3 cp = p - c;
  double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return done(0, 1);
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return done(0, d2 / (d2 - d6));
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return done(1 - w, w);
  }
  double sum = va + vb + vc;
  return done(vb / sum, vc / sum);
}

Bvh buildBvh(const std::vector<Vec3>& positions, const std::vector<Face>& faces, const BvhOptions& options) {
  Bvh bvh;
  if (faces.empty()) return bvh;
  std::vector<uint32_t> order(faces.size());
  std::iota(order.begin(), order.end(), 0u);
  std::vector<Vec3> centroid(faces.size());
  std::vector<Box3> bounds(faces.size());
  parallelChunks(faces.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t f = begin; f < end; ++f) {
      for (uint32_t v : faces[f]) bounds[f].add(positions[v]);
      centroid[f] = (positions[faces[f][0]] + positions[faces[f][1]] + positions[faces[f][2]]) / 3.0;
    }
  });
  Builder b{options, order, centroid, bounds, {}, {}, {}, {}, {}};
  b.nodes.reserve(2 * faces.size() / size_t(std::max(1, options.max_leaf_triangles)) + 1);
  b.build(0, uint32_t(faces.size()), 0);
  bvh.nodes = std::move(b.nodes);
  bvh.triangles.resize(faces.size());
  bvh.slot.resize(faces.size());
  parallelChunks(faces.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      uint32_t f = order[i];
      bvh.slot[f] = uint32_t(i);
      Vec3 a = positions[faces[f][0]];
      bvh.triangles[i] = {a, positions[faces[f][1]] - a, positions[faces[f][2]] - a, f};
    }
  });
  return bvh;
}

bool refitBvh(Bvh& bvh, const std::vector<Vec3>& positions, const std::vector<Face>& faces) {
  if (faces.size() != bvh.slot.size() || bvh.empty()) return false;
  for (BvhTriangle& t : bvh.triangles) {
    const Face& f = faces[t.face];
    const Vec3 a = positions[f[0]];
    t.a = a;
    t.ab = positions[f[1]] - a;
    t.ac = positions[f[2]] - a;
  }
  // Children (n + 1 and first) follow their parent in depth-first order.
  for (size_t n = bvh.nodes.size(); n-- > 0;) {
    BvhNode& node = bvh.nodes[n];
    Box3 box;
    if (node.count) {
      for (uint32_t i = node.first; i < node.first + node.count; ++i) {
        const BvhTriangle& t = bvh.triangles[i];
        box.add(t.a);
        box.add(t.a + t.ab);
        box.add(t.a + t.ac);
      }
    } else {
      for (uint32_t c : {uint32_t(n + 1), node.first}) {
        box.add(bvh.nodes[c].low());
        box.add(bvh.nodes[c].high());
      }
    }
    node.setBox(box);
  }
  return true;
}

void BvhNode::setBox(const Box3& box) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = float(box.lo[k]);
    if (double(lo[k]) > box.lo[k]) lo[k] = std::nextafter(lo[k], -std::numeric_limits<float>::infinity());
    hi[k] = float(box.hi[k]);
    if (double(hi[k]) < box.hi[k]) hi[k] = std::nextafter(hi[k], std::numeric_limits<float>::infinity());
  }
}

namespace {

// Search with an initial best (possibly from a hint); updates `best` in place.
void search(const Bvh& bvh, Vec3 p, ClosestPoint& best) {
  struct Entry {
    uint32_t node;
    double d2;
  };
  Entry stack[kStack];
  int top = 0;
  double d_root = boxDistance2(bvh.nodes[0], p);
  if (d_root < best.distance2) stack[top++] = {0, d_root};
  while (top > 0) {
    Entry e = stack[--top];
    if (e.d2 >= best.distance2) continue;
    const BvhNode& n = bvh.nodes[e.node];
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        const BvhTriangle& t = bvh.triangles[i];
        const Vec3 b = t.a + t.ab, c3 = t.a + t.ac;
        // The triangle's box is no farther than the triangle: past the best, the triangle cannot win.
        if (boxDistance2(triangleLow(t.a, b, c3), triangleHigh(t.a, b, c3), p) >= best.distance2) continue;
        ClosestPoint c = closestPointOnTriangle(p, t.a, b, c3);
        if (c.distance2 < best.distance2) {
          best = c;
          best.face = t.face;
        }
      }
      continue;
    }
    uint32_t near = e.node + 1, far = n.first;
    double d_near = boxDistance2(bvh.nodes[near], p), d_far = boxDistance2(bvh.nodes[far], p);
    if (d_far < d_near) {
      std::swap(near, far);
      std::swap(d_near, d_far);
    }
    assert(top + 2 <= kStack);
    if (d_far < best.distance2) stack[top++] = {far, d_far};
    if (d_near < best.distance2) stack[top++] = {near, d_near};
  }
}

}  // namespace

ClosestPoint closestPoint(const Bvh& bvh, Vec3 p, double max_distance2) {
  ClosestPoint best;
  best.distance2 = max_distance2;
  if (!bvh.empty()) search(bvh, p, best);
  if (best.face == Topology::kNone) best.distance2 = std::numeric_limits<double>::infinity();
  return best;
}

namespace {

// The hint face's closest point (an infinitely far one when there is no hint).
ClosestPoint fromHint(const Bvh& bvh, Vec3 p, uint32_t hint) {
  ClosestPoint best;
  if (hint < bvh.slot.size()) {
    const BvhTriangle& t = bvh.triangles[bvh.slot[hint]];
    best = closestPointOnTriangle(p, t.a, t.a + t.ab, t.a + t.ac);
    best.face = hint;
  }
  return best;
}

}  // namespace

ClosestPoint closestPointHinted(const Bvh& bvh, Vec3 p, uint32_t hint) {
  if (bvh.empty()) return {};
  ClosestPoint best = fromHint(bvh, p, hint);
  search(bvh, p, best);
  return best;
}

namespace {

// A group holds at most this many queries and scans at most this many leaves.
constexpr size_t kGroupQueries = 32;
constexpr size_t kGroupLeaves = 32;

// Whether the boxes overlap (closed intervals on every axis).
bool overlaps(const BvhNode& n, const Box3& b) {
  for (int k = 0; k < 3; ++k)
    if (double(n.lo[k]) > b.hi[k] || double(n.hi[k]) < b.lo[k]) return false;
  return true;
}

// The leaves whose boxes overlap `box`, in depth-first order; false when there are more than kGroupLeaves.
bool collectLeaves(const Bvh& bvh, const Box3& box, std::vector<uint32_t>& leaves) {
  leaves.clear();
  uint32_t stack[kStack];
  int top = 0;
  if (overlaps(bvh.nodes[0], box)) stack[top++] = 0;
  while (top > 0) {
    const uint32_t i = stack[--top];
    const BvhNode& n = bvh.nodes[i];
    if (n.count) {
      if (leaves.size() == kGroupLeaves) return false;
      leaves.push_back(i);
      continue;
    }
    assert(top + 2 <= kStack);
    if (overlaps(bvh.nodes[n.first], box)) stack[top++] = n.first;
    if (overlaps(bvh.nodes[i + 1], box)) stack[top++] = i + 1;
  }
  return true;
}

// A triangle of a group's leaves: its box and where it is.
struct Candidate {
  Vec3 lo, hi;
  uint32_t slot, face;
};

// The triangles of `leaves`, leaf after leaf.
void gatherCandidates(const Bvh& bvh, const std::vector<uint32_t>& leaves, std::vector<Candidate>& candidates) {
  candidates.clear();
  for (uint32_t l : leaves) {
    const BvhNode& leaf = bvh.nodes[l];
    for (uint32_t s = leaf.first; s < leaf.first + leaf.count; ++s) {
      const BvhTriangle& t = bvh.triangles[s];
      const Vec3 b = t.a + t.ab, c = t.a + t.ac;
      candidates.push_back({triangleLow(t.a, b, c), triangleHigh(t.a, b, c), s, t.face});
    }
  }
}

// Improves `best` (seeded) to p's closest point among the candidates of leaves whose boxes are nearer than it.
void scanCandidates(const Bvh& bvh, const std::vector<uint32_t>& leaves, const std::vector<Candidate>& candidates,
                    Vec3 p, ClosestPoint& best) {
  size_t first = 0;
  for (uint32_t l : leaves) {
    const BvhNode& leaf = bvh.nodes[l];
    const size_t last = first + leaf.count;
    if (boxDistance2(leaf, p) < best.distance2)
      for (size_t ci = first; ci < last; ++ci) {
        const Candidate& c = candidates[ci];
        if (c.face == best.face || boxDistance2(c.lo, c.hi, p) >= best.distance2) continue;
        const BvhTriangle& t = bvh.triangles[c.slot];
        ClosestPoint cp = closestPointOnTriangle(p, t.a, t.a + t.ab, t.a + t.ac);
        if (cp.distance2 < best.distance2) {
          best = cp;
          best.face = t.face;
        }
      }
    first = last;
  }
}

}  // namespace

void closestPointsHinted(const Bvh& bvh, const Vec3* queries, const uint32_t* hints, size_t n, ClosestPoint* out) {
  if (bvh.empty()) {
    for (size_t i = 0; i < n; ++i) out[i] = {};
    return;
  }
  // A group's box stays within about a mean edge length of a surface of this many triangles.
  const BvhNode& root = bvh.nodes[0];
  const double extent = length(root.high() - root.low()) / std::sqrt(double(bvh.triangles.size()));
  std::vector<uint32_t> leaves;
  leaves.reserve(kGroupLeaves);
  std::vector<Candidate> candidates;
  candidates.reserve(kGroupLeaves * 8);
  size_t i = 0;
  while (i < n) {
    // The group [i, j): queries seeded by their hints (else by the query before) whose search balls' box stays
    // within `extent`.
    Box3 box;
    size_t j = i;
    ClosestPoint seed;
    while (j < n && j - i < kGroupQueries) {
      const uint32_t own = hints ? hints[j] : Topology::kNone;
      const uint32_t hint = own != Topology::kNone ? own : j > 0 ? out[j - 1].face : Topology::kNone;
      seed = fromHint(bvh, queries[j], hint);
      const double r = seed.distance();
      Box3 grown = box;
      grown.add(queries[j] - Vec3{r, r, r});
      grown.add(queries[j] + Vec3{r, r, r});
      const Vec3 e = grown.extent();
      if (!(std::max({e.x, e.y, e.z}) <= extent)) break;
      box = grown;
      out[j++] = seed;
    }
    if (j == i) {  // a query too far from its seed for any group: searched alone
      out[i] = seed;
      search(bvh, queries[i], out[i]);
      ++i;
      continue;
    }
    if (!collectLeaves(bvh, box, leaves)) {
      for (size_t k = i; k < j; ++k) search(bvh, queries[k], out[k]);
    } else {
      gatherCandidates(bvh, leaves, candidates);
      for (size_t k = i; k < j; ++k) scanCandidates(bvh, leaves, candidates, queries[k], out[k]);
    }
    i = j;
  }
}

std::vector<uint32_t> mortonOrder(const std::vector<Vec3>& points) {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi = -lo;
  for (const Vec3& p : points) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  const double to_cell = extent > 0 ? 1023.0 / extent : 0.0;
  // Spreads the 10 low bits of v to every third bit.
  auto spread = [](uint32_t v) {
    v = (v | (v << 16)) & 0x030000FFu;
    v = (v | (v << 8)) & 0x0300F00Fu;
    v = (v | (v << 4)) & 0x030C30C3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
  };
  auto cell = [&](double c, double l) { return uint32_t(std::clamp((c - l) * to_cell, 0.0, 1023.0)); };
  std::vector<std::pair<uint32_t, uint32_t>> keyed(points.size());
  for (uint32_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i];
    keyed[i] = {spread(cell(p.x, lo.x)) | spread(cell(p.y, lo.y)) << 1 | spread(cell(p.z, lo.z)) << 2, i};
  }
  tbb::parallel_sort(keyed.begin(), keyed.end());  // (key, index) pairs are unique: one order for any thread count
  std::vector<uint32_t> order(points.size());
  for (size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

std::vector<ClosestPoint> closestPoints(const Bvh& bvh, const std::vector<Vec3>& queries) {
  std::vector<ClosestPoint> out(queries.size());
  if (bvh.empty()) return out;
  parallelChunks(queries.size(), 4096, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) out[i] = closestPoint(bvh, queries[i]);
  });
  return out;
}

}  // namespace mcgim
