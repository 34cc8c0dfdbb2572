// Small mesh holes closed before §4.1 (close_holes.h): boundary loops traced on the halfedges, measured against
// the budget's sample density, filled by a triangle or a fan.
#include "close_holes.h"

#include <cmath>
#include <numbers>

#include "union_find.h"

namespace mcgim {
namespace {

// A boundary loop: its boundary halfedges in order (each one's end is the next one's start).
using Loop = std::vector<uint32_t>;

// Every boundary loop of a manifold mesh, each starting at its lowest halfedge, in the order of those.
std::vector<Loop> boundaryLoops(const Mesh& mesh, const Topology& topology) {
  std::vector<uint32_t> out(mesh.positions.size(), Topology::kNone);  // a vertex's outgoing boundary halfedge
  for (uint32_t h = 0; h < topology.twin.size(); ++h)
    if (topology.twin[h] == Topology::kNone) out[Topology::from(mesh, h)] = h;
  std::vector<char> seen(topology.twin.size(), 0);
  std::vector<Loop> loops;
  for (uint32_t h = 0; h < topology.twin.size(); ++h) {
    if (topology.twin[h] != Topology::kNone || seen[h]) continue;
    Loop loop;
    for (uint32_t g = h; g != Topology::kNone && !seen[g]; g = out[Topology::to(mesh, g)]) {
      seen[g] = 1;
      loop.push_back(g);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

// The area of each connected component (through shared vertices), indexed by its smallest vertex.
std::vector<double> componentAreas(const Mesh& mesh, UnionFind& components) {
  for (const Face& f : mesh.faces) {
    components.unite(f[0], f[1]);
    components.unite(f[0], f[2]);
  }
  std::vector<double> area(mesh.positions.size(), 0.0);
  for (const Face& f : mesh.faces) {
    const Vec3 &a = mesh.positions[f[0]], &b = mesh.positions[f[1]], &c = mesh.positions[f[2]];
    area[components.find(f[0])] += 0.5 * length(cross(b - a, c - a));
  }
  return area;
}

// A loop's length and the area of its fan from the mean of its corners.
struct LoopShape {
  double length = 0, fill_area = 0;
  Vec3 centre;
};

LoopShape measureLoop(const Mesh& mesh, const Loop& loop) {
  LoopShape s;
  for (uint32_t h : loop) s.centre = s.centre + mesh.positions[Topology::from(mesh, h)];
  s.centre = s.centre * (1.0 / double(loop.size()));
  for (uint32_t h : loop) {
    const Vec3& a = mesh.positions[Topology::from(mesh, h)];
    const Vec3& b = mesh.positions[Topology::to(mesh, h)];
    s.length += length(b - a);
    s.fill_area += 0.5 * length(cross(a - s.centre, b - s.centre));
  }
  return s;
}

// Appends the fill of `loop` to `out` (mesh's copy): halfedge a→b of the loop gets the face b, a, centre (or,
// for three edges, the one face of its corners in reverse), the twin of every boundary halfedge.
void fillLoop(const Mesh& mesh, const Loop& loop, const LoopShape& shape, Mesh& out) {
  const bool uvs = !mesh.corner_uvs.empty();
  const auto cornerUv = [&](uint32_t h, int end) { return mesh.corner_uvs[3 * (h / 3) + (h % 3 + end) % 3]; };
  if (loop.size() == 3) {
    out.faces.push_back({Topology::from(mesh, loop[0]), Topology::from(mesh, loop[2]), Topology::from(mesh, loop[1])});
    if (uvs)
      for (uint32_t h : {loop[0], loop[2], loop[1]}) out.corner_uvs.push_back(cornerUv(h, 0));
    return;
  }
  const uint32_t centre = uint32_t(out.positions.size());
  out.positions.push_back(shape.centre);
  Vec2 centre_uv;
  if (uvs) {
    for (uint32_t h : loop) centre_uv = centre_uv + cornerUv(h, 0);
    centre_uv = centre_uv * (1.0 / double(loop.size()));
  }
  for (uint32_t h : loop) {
    out.faces.push_back({Topology::to(mesh, h), Topology::from(mesh, h), centre});
    if (uvs) {
      out.corner_uvs.push_back(cornerUv(h, 1));
      out.corner_uvs.push_back(cornerUv(h, 0));
      out.corner_uvs.push_back(centre_uv);
    }
  }
}

}  // namespace

ClosedHoles closeSmallHoles(const Mesh& mesh, const Topology& topology, size_t budget,
                            const CloseHolesOptions& options) {
  ClosedHoles r;
  if (budget == 0 || !(options.min_samples > 0)) return r;
  UnionFind components(mesh.positions.size());
  const std::vector<double> component_area = componentAreas(mesh, components);
  double area = 0;
  for (double a : component_area) area += a;
  if (!(area > 0)) return r;
  const double density = std::sqrt(kPredictedPackingEfficiency * double(budget) / area);  // samples per length
  for (const Loop& loop : boundaryLoops(mesh, topology)) {
    if (loop.size() < 3) continue;
    const LoopShape shape = measureLoop(mesh, loop);
    if (shape.length * density >= options.min_samples) continue;
    const double own = component_area[components.find(Topology::from(mesh, loop[0]))];
    const double roundness = 4 * std::numbers::pi * shape.fill_area / (shape.length * shape.length);
    if (shape.fill_area > options.max_component_fraction * own || !(roundness >= options.min_roundness)) {
      ++r.kept_small;
      continue;
    }
    if (r.holes++ == 0) r.mesh = mesh;
    const size_t before = r.mesh.faces.size();
    fillLoop(mesh, loop, shape, r.mesh);
    r.faces_added += r.mesh.faces.size() - before;
  }
  return r;
}

}  // namespace mcgim
