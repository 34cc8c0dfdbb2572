// §3 reconstruction of an MCGIM on the CPU. The reference for shaders/expand.comp: every float operation
// here is written out in the order the header states, and this file is compiled with -ffp-contract=off.
#include "reconstruct.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <numeric>

namespace mcgim {

namespace {

// Squared length as ((dx*dx + dy*dy) + dz*dz) in float (§3 shorter diagonal).
float squaredDistance(const Float3& p, const Float3& q) {
  float dx = p[0] - q[0];
  float dy = p[1] - q[1];
  float dz = p[2] - q[2];
  return (dx * dx + dy * dy) + dz * dz;
}

bool samePosition(const Float3& p, const Float3& q) { return p[0] == q[0] && p[1] == q[1] && p[2] == q[2]; }

bool lessPosition(const Float3& p, const Float3& q) {
  if (p[0] != q[0]) return p[0] < q[0];
  if (p[1] != q[1]) return p[1] < q[1];
  return p[2] < q[2];
}

// Defined samples sorted by position, ties by sample index: groups of equal positions are contiguous and
// each group starts with its lowest sample index.
std::vector<uint32_t> samplesByPosition(const GeometryImage& image) {
  std::vector<uint32_t> order;
  order.reserve(image.size());
  for (size_t i = 0; i < image.size(); ++i)
    if (image.defined(i)) order.push_back(uint32_t(i));
  tbb::parallel_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {  // a total order: one result
    const Float3& p = image.position[a];
    const Float3& q = image.position[b];
    if (lessPosition(p, q)) return true;
    if (lessPosition(q, p)) return false;
    return a < b;
  });
  return order;
}

}  // namespace

bool degenerateTriangle(const GeometryImage& image, const Face& t) {
  const Float3 &p = image.position[t[0]], &q = image.position[t[1]], &r = image.position[t[2]];
  return samePosition(p, q) || samePosition(q, r) || samePosition(r, p);
}

int quadTriangles(const GeometryImage& image, int x, int y, std::array<Face, 2>& out) {
  assert(x >= 0 && y >= 0 && x + 1 < image.width && y + 1 < image.height);
  const uint32_t a = uint32_t(image.index(x, y));
  const uint32_t b = uint32_t(image.index(x + 1, y));
  const uint32_t c = uint32_t(image.index(x + 1, y + 1));
  const uint32_t d = uint32_t(image.index(x, y + 1));
  const bool da = image.defined(a), db = image.defined(b), dc = image.defined(c), dd = image.defined(d);
  const int count = int(da) + int(db) + int(dc) + int(dd);
  if (count < 3) return 0;
  if (count == 3) {
    // The defined corners in the cyclic order a, b, c, d.
    if (!da)
      out[0] = {b, c, d};
    else if (!db)
      out[0] = {a, c, d};
    else if (!dc)
      out[0] = {a, b, d};
    else
      out[0] = {a, b, c};
    return 1;
  }
  const float ac = squaredDistance(image.position[a], image.position[c]);
  const float bd = squaredDistance(image.position[b], image.position[d]);
  if (ac <= bd) {
    out[0] = {a, b, c};
    out[1] = {a, c, d};
  } else {
    out[0] = {a, b, d};
    out[1] = {b, c, d};
  }
  return 2;
}

Float3 sampleNormal(const GeometryImage& image, int x, int y) {
  assert(x >= 0 && y >= 0 && x < image.width && y < image.height);
  if (!image.defined(x, y)) return Float3{0, 0, 0};
  const Float3& p = image.position[image.index(x, y)];
  auto at = [&](int nx, int ny) -> const Float3& {
    return image.defined(nx, ny) ? image.position[image.index(nx, ny)] : p;
  };
  const Float3& right = at(x + 1, y);
  const Float3& left = at(x - 1, y);
  const Float3& up = at(x, y + 1);
  const Float3& down = at(x, y - 1);
  const float ux = right[0] - left[0], uy = right[1] - left[1], uz = right[2] - left[2];
  const float vx = up[0] - down[0], vy = up[1] - down[1], vz = up[2] - down[2];
  const float nx = uy * vz - uz * vy;
  const float ny = uz * vx - ux * vz;
  const float nz = ux * vy - uy * vx;
  const float len = std::sqrt((nx * nx + ny * ny) + nz * nz);
  if (!(len > 0) || !std::isfinite(len)) return Float3{0, 0, 0};
  return Float3{nx / len, ny / len, nz / len};
}

std::vector<Vec3> vertexSampleNormals(const GeometryImage& image, const std::vector<uint32_t>& vertex_sample) {
  std::vector<Vec3> normals(vertex_sample.size());
  for (size_t v = 0; v < vertex_sample.size(); ++v) {
    const size_t s = vertex_sample[v];
    const Float3 n = sampleNormal(image, int(s % size_t(image.width)), int(s / size_t(image.width)));
    normals[v] = {n[0], n[1], n[2]};
  }
  return normals;
}

Reconstruction reconstruct(const GeometryImage& image) {
  Reconstruction r;
  r.normals.resize(image.size());
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) r.normals[image.index(x, y)] = sampleNormal(image, x, y);
  // At most two triangles per defined sample: a sample is in at most 4 quads, 4q4 + 3q3 <= 4D, so
  // 2q4 + q3 <= 2D.
  r.triangles.reserve(2 * countDefined(image));
  std::array<Face, 2> quad;
  for (int y = 0; y + 1 < image.height; ++y)
    for (int x = 0; x + 1 < image.width; ++x) {
      const int n = quadTriangles(image, x, y, quad);
      for (int k = 0; k < n; ++k) r.triangles.push_back(quad[k]);
    }
  return r;
}

Mesh reconstructionMesh(const GeometryImage& image, bool weld, std::vector<uint32_t>* vertex_sample) {
  Mesh mesh;
  mesh.source = image.source;
  std::vector<uint32_t> sample_vertex(image.size(), Topology::kNone);
  std::vector<uint32_t> first_sample;
  if (weld) {
    const std::vector<uint32_t> order = samplesByPosition(image);
    for (size_t k = 0; k < order.size(); ++k) {
      if (k == 0 || !samePosition(image.position[order[k - 1]], image.position[order[k]]))
        first_sample.push_back(order[k]);
      sample_vertex[order[k]] = uint32_t(first_sample.size() - 1);
    }
    // Number the welded vertices in the order of their first sample, so the mesh reads like the image.
    std::vector<uint32_t> rank(first_sample.size());
    std::iota(rank.begin(), rank.end(), 0u);
    std::sort(rank.begin(), rank.end(), [&](uint32_t a, uint32_t b) { return first_sample[a] < first_sample[b]; });
    std::vector<uint32_t> new_index(rank.size());
    for (size_t k = 0; k < rank.size(); ++k) new_index[rank[k]] = uint32_t(k);
    for (uint32_t& v : sample_vertex)
      if (v != Topology::kNone) v = new_index[v];
    std::vector<uint32_t> sorted_first(first_sample.size());
    for (size_t k = 0; k < rank.size(); ++k) sorted_first[k] = first_sample[rank[k]];
    first_sample = std::move(sorted_first);
  } else {
    for (size_t i = 0; i < image.size(); ++i)
      if (image.defined(i)) {
        sample_vertex[i] = uint32_t(first_sample.size());
        first_sample.push_back(uint32_t(i));
      }
  }
  mesh.positions.reserve(first_sample.size());
  for (uint32_t s : first_sample) {
    const Float3& p = image.position[s];
    mesh.positions.push_back(Vec3{p[0], p[1], p[2]});
  }
  const Reconstruction r = reconstruct(image);
  mesh.faces.reserve(r.triangles.size());
  for (const Face& t : r.triangles)
    mesh.faces.push_back({sample_vertex[t[0]], sample_vertex[t[1]], sample_vertex[t[2]]});
  if (weld) {
    // Degenerate (a repeated welded vertex) and duplicate (the vertex set of an earlier face) triangles go.
    std::vector<std::pair<Face, uint32_t>> keys;
    keys.reserve(mesh.faces.size());
    for (uint32_t f = 0; f < mesh.faces.size(); ++f) {
      Face k = mesh.faces[f];
      std::sort(k.begin(), k.end());
      if (k[0] == k[1] || k[1] == k[2]) continue;
      keys.push_back({k, f});
    }
    std::sort(keys.begin(), keys.end());
    std::vector<char> keep(mesh.faces.size(), 0);
    for (size_t k = 0; k < keys.size(); ++k)
      if (k == 0 || keys[k].first != keys[k - 1].first) keep[keys[k].second] = 1;
    std::vector<Face> faces;
    for (uint32_t f = 0; f < mesh.faces.size(); ++f)
      if (keep[f]) faces.push_back(mesh.faces[f]);
    mesh.faces = std::move(faces);
  }
  if (vertex_sample) *vertex_sample = std::move(first_sample);
  return mesh;
}

ReconstructionStats measureReconstruction(const GeometryImage& image) {
  ReconstructionStats s;
  s.samples = image.size();
  s.defined_samples = countDefined(image);
  const std::vector<uint32_t> order = samplesByPosition(image);
  for (size_t k = 0; k < order.size(); ++k)
    if (k == 0 || !samePosition(image.position[order[k - 1]], image.position[order[k]])) ++s.unique_vertices;
  std::array<Face, 2> quad;
  for (int y = 0; y + 1 < image.height; ++y)
    for (int x = 0; x + 1 < image.width; ++x) {
      const int n = quadTriangles(image, x, y, quad);
      s.triangles += size_t(n);
      for (int k = 0; k < n; ++k) {
        if (degenerateTriangle(image, quad[k])) ++s.degenerate_triangles;
      }
    }
  s.packing_efficiency = s.samples ? double(s.defined_samples) / double(s.samples) : 0.0;
  return s;
}

Watertightness measureWatertightness(const GeometryImage& image, const MeshStats& reference) {
  Watertightness w;
  // §4.5: reconstructionMesh(weld = true) merges identical positions and drops the triangles that
  // unification collapses (repeated welded vertex) and duplicates. Faces of zero area but three distinct
  // positions are kept: they are part of the 2-manifold. cleanMesh only removes samples no triangle uses.
  LoadOptions clean;
  clean.weld = false;
  clean.drop_degenerate = false;
  clean.drop_duplicate = false;
  clean.make_manifold = false;
  const Mesh mesh = cleanMesh(reconstructionMesh(image, true), clean);
  w.stats = measureMesh(mesh);
  w.nonmanifold_edges = w.stats.nonmanifold_edges;
  w.nonmanifold_vertices = w.stats.nonmanifold_vertices;
  w.boundary_edges = w.stats.boundary_edges;
  if (w.nonmanifold_edges > 0)
    w.reason = std::to_string(w.nonmanifold_edges) + " non-manifold edges";
  else if (w.nonmanifold_vertices > 0)
    w.reason = std::to_string(w.nonmanifold_vertices) + " non-manifold vertices";
  auto mismatch = [&](const char* what, long got, long want) {
    if (w.reason.empty() && got != want)
      w.reason = std::string(what) + " " + std::to_string(got) + " (reference " + std::to_string(want) + ")";
  };
  if (w.reason.empty() && mesh.faces.empty()) w.reason = "no triangles";
  mismatch("components", long(w.stats.components), long(reference.components));
  mismatch("genus", w.stats.genus, reference.genus);
  const size_t closed = std::min(closedHoles(image), reference.boundary_loops);
  mismatch("boundary loops", long(w.stats.boundary_loops), long(reference.boundary_loops - closed));
  w.watertight = w.reason.empty();
  return w;
}

}  // namespace mcgim
