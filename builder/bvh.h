// Closest-point queries on a triangle soup: a bounding volume hierarchy in flat arrays (binned SAH split,
// depth-first node order) and the exact closest point on a triangle. Used by the surface metrics (§5 PSNR)
// and by geometry image optimization (§4.6 projections).
#pragma once

#include <vector>

#include "mesh.h"

namespace mcgim {

struct BvhOptions {
  int max_leaf_triangles = 4;  // leaves hold at most this many triangles
  int bins = 16;               // SAH bins per axis
};

// Node n is inner when count == 0: its children are n + 1 and `first`. A leaf holds the triangles
// [first, first + count) of Bvh::triangles.
// The box is stored in float, rounded outwards (it still bounds its triangles), so a node is 32 bytes.
struct BvhNode {
  float lo[3] = {}, hi[3] = {};
  uint32_t first = 0, count = 0;
  void setBox(const Box3& box);
  Vec3 low() const { return {lo[0], lo[1], lo[2]}; }
  Vec3 high() const { return {hi[0], hi[1], hi[2]}; }
};

// One triangle as a, b - a, c - a, with the index of its face in the input.
struct BvhTriangle {
  Vec3 a, ab, ac;
  uint32_t face = 0;
};

struct Bvh {
  std::vector<BvhNode> nodes;  // nodes[0] is the root; empty when there are no triangles
  std::vector<BvhTriangle> triangles;
  std::vector<uint32_t> slot;  // per input face: its index in `triangles`
  bool empty() const { return nodes.empty(); }
};

// Every face, degenerate ones included (their closest points stay exact). Faces must index `positions`.
Bvh buildBvh(const std::vector<Vec3>& positions, const std::vector<Face>& faces, const BvhOptions& options = {});

// The same tree over moved triangles: `faces` has as many faces as the BVH was built from, face f taking
// triangle slot[f]'s place (its vertices may differ, e.g. a flipped quad diagonal), and every node's box is
// recomputed bottom-up. O(n), for §4.6's projections onto a surface that moves a little per iteration;
// queries stay exact (only their speed depends on how well the old tree fits). Returns false, leaving the
// BVH untouched, when the face count differs.
bool refitBvh(Bvh& bvh, const std::vector<Vec3>& positions, const std::vector<Face>& faces);

// The closest point of a triangle: point = (1 - u - v)·a + u·b + v·c, with u, v, 1 - u - v in [0, 1].
struct ClosestPoint {
  uint32_t face = Topology::kNone;  // kNone when nothing lies within the search radius
  double u = 0, v = 0;
  Vec3 point;
  double distance2 = std::numeric_limits<double>::infinity();
  double distance() const { return std::sqrt(distance2); }
};

// Exact closest point of the triangle (a, b, c) to p (Voronoi regions of vertices, edges, face).
ClosestPoint closestPointOnTriangle(Vec3 p, Vec3 a, Vec3 b, Vec3 c);

// Closest point of the whole soup to p among points closer than sqrt(max_distance2); ties go to the
// first triangle found. `face` is kNone for an empty BVH or when nothing is within range.
ClosestPoint closestPoint(const Bvh& bvh, Vec3 p, double max_distance2 = std::numeric_limits<double>::infinity());

// closestPoint, seeded with the distance to face `hint` (an input face index, or kNone): the same distance,
// found faster when the hint is near; on exact ties the face may differ from closestPoint's.
ClosestPoint closestPointHinted(const Bvh& bvh, Vec3 p, uint32_t hint);

// closestPointHinted(bvh, queries[i], hints[i]) into out[i] for every i, exact alike; a query whose hint is kNone
// (every query when `hints` is null) is seeded by the previous query's result instead. Queries in a spatially coherent
// order (mortonOrder) run in groups of near ones, and each group traverses the tree once: every leaf whose box meets
// the group's search balls (the hint distances) is collected and every query of the group scans only those leaves'
// triangles. Serial; the result depends on nothing but the arguments.
void closestPointsHinted(const Bvh& bvh, const Vec3* queries, const uint32_t* hints, size_t n, ClosestPoint* out);

// closestPoint for every query, in parallel (parallel.h). The result does not depend on the thread count. Queries given
// in a spatially coherent order run fastest.
std::vector<ClosestPoint> closestPoints(const Bvh& bvh, const std::vector<Vec3>& queries);

// A permutation of `points` along a Z-order (Morton) curve of their bounding box (30 bits per point, ties by
// index): queries issued in this order visit neighbouring BVH nodes one after another. Deterministic.
std::vector<uint32_t> mortonOrder(const std::vector<Vec3>& points);

}  // namespace mcgim
