// Mesh clean-up, halfedge connectivity and statistics (mesh.h). Every step sorts or counts flat arrays:
// O(n log n) in the mesh size, no per-edge maps, results independent of hash or pointer order.
#include "mesh.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>

#include "union_find.h"

namespace mcgim {
namespace {

constexpr uint32_t kNone = 0xFFFFFFFFu;

// A face is degenerate when twice its area is below this fraction of its longest edge squared, i.e. its
// height is below 1e-12 of its length: far below what float input coordinates resolve, so only faces that
// are exactly flat (collinear corners) in the input are caught. Scale-free by construction.
constexpr double kDegenerateRelArea = 1e-12;

// Largest coordinate magnitude a loaded mesh may have. MCGIM samples are floats and the §3 diagonal test sums
// squared float differences, which must stay below FLT_MAX ≈ 3.4e38: 3·(2·1e18)² ≈ 1.2e37. Finite doubles
// beyond it (a PLY double, an OBJ number tinyobjloader rounds to float infinity) are bad input.
constexpr double kMaxCoordinate = 1e18;

uint32_t heFrom(const std::vector<Face>& faces, uint32_t h) { return faces[h / 3][h % 3]; }

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}
uint32_t heTo(const std::vector<Face>& faces, uint32_t h) { return faces[h / 3][(h % 3 + 1) % 3]; }
uint32_t heNext(uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }

// The undirected edges of a face list: halfedges sorted by (edge key, halfedge); group g holds
// order[start[g] .. start[g+1]).
struct EdgeGroups {
  std::vector<uint32_t> order;
  std::vector<uint32_t> start;
  size_t count() const { return start.size() - 1; }
  size_t size(size_t g) const { return start[g + 1] - start[g]; }
};

// Counting sort by the smaller endpoint, then a sort by the larger endpoint inside each (small) bucket:
// O(n) for meshes of bounded valence.
EdgeGroups groupEdges(const std::vector<Face>& faces) {
  const size_t n = faces.size() * 3;
  uint32_t max_vertex = 0;
  for (const Face& f : faces) max_vertex = std::max({max_vertex, f[0], f[1], f[2]});
  const size_t buckets = faces.empty() ? 0 : size_t(max_vertex) + 1;
  std::vector<uint32_t> offsets(buckets + 1, 0);
  for (uint32_t h = 0; h < n; ++h) ++offsets[std::min(heFrom(faces, h), heTo(faces, h)) + 1];
  for (size_t b = 0; b < buckets; ++b) offsets[b + 1] += offsets[b];
  std::vector<std::pair<uint32_t, uint32_t>> sorted(n);  // (larger endpoint, halfedge)
  {
    std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (uint32_t h = 0; h < n; ++h) {
      uint32_t a = heFrom(faces, h), b = heTo(faces, h);
      sorted[fill[std::min(a, b)]++] = {std::max(a, b), h};
    }
  }
  EdgeGroups groups;
  groups.order.resize(n);
  for (size_t b = 0; b < buckets; ++b) {
    std::sort(sorted.begin() + offsets[b], sorted.begin() + offsets[b + 1]);
    for (uint32_t i = offsets[b]; i < offsets[b + 1]; ++i) {
      groups.order[i] = sorted[i].second;
      if (i == offsets[b] || sorted[i].first != sorted[i - 1].first) groups.start.push_back(i);
    }
  }
  groups.start.push_back(uint32_t(n));
  return groups;
}

// Two halfedges of opposite direction and nothing else: the only edges the halfedge structure twins.
bool manifoldPair(const std::vector<Face>& faces, const EdgeGroups& groups, size_t g) {
  if (groups.size(g) != 2) return false;
  uint32_t h0 = groups.order[groups.start[g]], h1 = groups.order[groups.start[g] + 1];
  return heFrom(faces, h0) == heTo(faces, h1) && heTo(faces, h0) == heFrom(faces, h1);
}

// Corners (3f+k, at vertex faces[f][k]) listed per vertex in increasing corner order.
struct VertexCorners {
  std::vector<uint32_t> offsets, corners;
};
VertexCorners cornersByVertex(const std::vector<Face>& faces, size_t vertex_count) {
  VertexCorners vc;
  vc.offsets.assign(vertex_count + 1, 0);
  for (const Face& f : faces)
    for (uint32_t v : f) ++vc.offsets[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) vc.offsets[v + 1] += vc.offsets[v];
  vc.corners.resize(faces.size() * 3);
  std::vector<uint32_t> fill(vc.offsets.begin(), vc.offsets.end() - 1);
  for (uint32_t c = 0; c < vc.corners.size(); ++c) vc.corners[fill[faces[c / 3][c % 3]]++] = c;
  return vc;
}

// Fans around vertices. `manifold` joins the corners of two faces at a vertex when they share a manifold
// edge there; `any` also joins them across non-manifold edges. A vertex whose corners form more than one
// `any` class is a non-manifold vertex (its faces form several fans); the `manifold` classes are the fans
// the repair gives a vertex each.
struct FanAnalysis {
  size_t nonmanifold_edges = 0;
  size_t nonmanifold_vertices = 0;
  UnionFind manifold{0};
  VertexCorners vc;
};

FanAnalysis analyzeFans(const std::vector<Face>& faces, size_t vertex_count, const EdgeGroups& groups) {
  FanAnalysis fa;
  const size_t corners = faces.size() * 3;
  fa.manifold = UnionFind(corners);
  UnionFind any(corners);
  for (size_t g = 0; g < groups.count(); ++g) {
    const uint32_t* hs = &groups.order[groups.start[g]];
    const size_t n = groups.size(g);
    if (n == 1) continue;
    if (manifoldPair(faces, groups, g)) {
      fa.manifold.unite(hs[0], heNext(hs[1]));
      fa.manifold.unite(heNext(hs[0]), hs[1]);
      any.unite(hs[0], heNext(hs[1]));
      any.unite(heNext(hs[0]), hs[1]);
      continue;
    }
    ++fa.nonmanifold_edges;
    const uint32_t a = heFrom(faces, hs[0]);
    for (size_t i = 1; i < n; ++i) {
      bool same = heFrom(faces, hs[i]) == a;
      any.unite(hs[0], same ? hs[i] : heNext(hs[i]));
      any.unite(heNext(hs[0]), same ? heNext(hs[i]) : hs[i]);
    }
  }
  fa.vc = cornersByVertex(faces, vertex_count);
  std::vector<uint32_t> seen(corners, kNone);
  for (uint32_t v = 0; v < vertex_count; ++v) {
    size_t classes = 0;
    for (uint32_t i = fa.vc.offsets[v]; i < fa.vc.offsets[v + 1]; ++i) {
      uint32_t root = any.find(fa.vc.corners[i]);
      if (seen[root] != v) {
        seen[root] = v;
        ++classes;
      }
    }
    if (classes > 1) ++fa.nonmanifold_vertices;
  }
  return fa;
}

void keepFaces(Mesh& mesh, const std::vector<char>& keep) {
  size_t out = 0;
  const bool uvs = mesh.corner_uvs.size() == mesh.faces.size() * 3;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep[f]) continue;
    mesh.faces[out] = mesh.faces[f];
    if (uvs)
      for (int k = 0; k < 3; ++k) mesh.corner_uvs[3 * out + k] = mesh.corner_uvs[3 * f + k];
    ++out;
  }
  mesh.faces.resize(out);
  if (uvs) mesh.corner_uvs.resize(out * 3);
}

// Vertices keep their relative order; remap[v] is the new index or kNone.
void remapVertices(Mesh& mesh, const std::vector<uint32_t>& remap, size_t new_count) {
  std::vector<Vec3> positions(new_count);
  for (size_t v = 0; v < remap.size(); ++v)
    if (remap[v] != kNone) positions[remap[v]] = mesh.positions[v];
  mesh.positions = std::move(positions);
  for (Face& f : mesh.faces)
    for (uint32_t& v : f) v = remap[v];
}

// A total order on doubles as unsigned integers (-0 folded onto +0), so sorting stays well defined even if
// a caller breaks the finite-positions precondition.
uint64_t orderKey(double x) {
  if (x == 0) x = 0.0;
  uint64_t b = std::bit_cast<uint64_t>(x);
  return (b >> 63) ? ~b : b | (uint64_t(1) << 63);
}

// Identical positions (exact equality; -0 equals +0) merge into the first occurrence.
size_t weld(Mesh& mesh) {
  const size_t n = mesh.positions.size();
  struct Keyed {
    uint64_t x, y, z;
    uint32_t v;
    auto operator<=>(const Keyed&) const = default;
  };
  std::vector<Keyed> keyed(n);
  for (uint32_t v = 0; v < n; ++v) {
    const Vec3& q = mesh.positions[v];
    keyed[v] = {orderKey(q.x), orderKey(q.y), orderKey(q.z), v};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<uint32_t> representative(n);
  for (size_t i = 0; i < n; ++i) {
    const Keyed& k = keyed[i];
    bool same = i > 0 && k.x == keyed[i - 1].x && k.y == keyed[i - 1].y && k.z == keyed[i - 1].z;
    representative[k.v] = same ? representative[keyed[i - 1].v] : k.v;
  }
  std::vector<uint32_t> remap(n);
  uint32_t count = 0;
  for (uint32_t v = 0; v < n; ++v) remap[v] = representative[v] == v ? count++ : remap[representative[v]];
  remapVertices(mesh, remap, count);
  return n - count;
}

size_t dropDegenerate(Mesh& mesh, bool zero_area) {
  std::vector<char> keep(mesh.faces.size(), 1);
  size_t dropped = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Face& t = mesh.faces[f];
    bool bad = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (!bad && zero_area) {
      Vec3 a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
      double longest2 = std::max({length2(b - a), length2(c - b), length2(a - c)});
      bad = length(cross(b - a, c - a)) <= kDegenerateRelArea * longest2;
    }
    if (bad) {
      keep[f] = 0;
      ++dropped;
    }
  }
  if (dropped) keepFaces(mesh, keep);
  return dropped;
}

// Faces with the same vertex set as an earlier face, whatever their winding.
size_t dropDuplicates(Mesh& mesh) {
  const size_t n = mesh.faces.size();
  std::vector<std::pair<Face, uint32_t>> sorted(n);
  for (uint32_t f = 0; f < n; ++f) {
    Face t = mesh.faces[f];
    std::sort(t.begin(), t.end());
    sorted[f] = {t, f};
  }
  std::sort(sorted.begin(), sorted.end());
  std::vector<char> keep(n, 1);
  size_t dropped = 0;
  for (size_t i = 1; i < n; ++i)
    if (sorted[i].first == sorted[i - 1].first) {
      keep[sorted[i].second] = 0;
      ++dropped;
    }
  if (dropped) keepFaces(mesh, keep);
  return dropped;
}

size_t dropUnreferenced(Mesh& mesh) {
  const size_t n = mesh.positions.size();
  std::vector<uint32_t> remap(n, kNone);
  for (const Face& f : mesh.faces)
    for (uint32_t v : f) remap[v] = 0;
  uint32_t count = 0;
  for (size_t v = 0; v < n; ++v)
    if (remap[v] != kNone) remap[v] = count++;
  if (count != n) remapVertices(mesh, remap, count);
  return n - count;
}

// Gives every fan of a vertex its own copy of the vertex (the first fan, by lowest corner, keeps the original
// index; copies are appended in vertex then corner order). Fans join only across manifold edges, so this also
// cuts the mesh along every non-manifold edge. Returns the number of copies.
size_t splitFans(Mesh& mesh, FanAnalysis& fa) {
  const size_t corners = mesh.faces.size() * 3;
  std::vector<uint32_t> seen(corners, kNone), assigned(corners, kNone);
  const size_t original = mesh.positions.size();
  std::vector<uint32_t> corner_vertex(corners);
  for (uint32_t v = 0; v < original; ++v) {
    bool first = true;
    for (uint32_t i = fa.vc.offsets[v]; i < fa.vc.offsets[v + 1]; ++i) {
      uint32_t c = fa.vc.corners[i];
      uint32_t root = fa.manifold.find(c);
      if (seen[root] != v) {
        seen[root] = v;
        if (first) {
          assigned[root] = v;
          first = false;
        } else {
          assigned[root] = uint32_t(mesh.positions.size());
          mesh.positions.push_back(mesh.positions[v]);
        }
      }
      corner_vertex[c] = assigned[root];
    }
  }
  for (uint32_t c = 0; c < corners; ++c) mesh.faces[c / 3][c % 3] = corner_vertex[c];
  return mesh.positions.size() - original;
}

// Splitting fans resolves every non-manifold edge unless two of its faces stay connected around both of its
// ends (possible only in non-orientable or otherwise pathological neighbourhoods). Such faces are detached:
// every face of a remaining non-manifold edge but its first gets its own three vertices.
size_t detachRemaining(Mesh& mesh) {
  EdgeGroups groups = groupEdges(mesh.faces);
  std::vector<char> detach(mesh.faces.size(), 0);
  for (size_t g = 0; g < groups.count(); ++g) {
    if (groups.size(g) < 2 || manifoldPair(mesh.faces, groups, g)) continue;
    for (uint32_t i = groups.start[g] + 1; i < groups.start[g + 1]; ++i) detach[groups.order[i] / 3] = 1;
  }
  size_t added = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!detach[f]) continue;
    for (uint32_t& v : mesh.faces[f]) {
      mesh.positions.push_back(mesh.positions[v]);
      v = uint32_t(mesh.positions.size() - 1);
      ++added;
    }
  }
  return added;
}

void makeManifold(Mesh& mesh, LoadReport& r) {
  FanAnalysis fa = analyzeFans(mesh.faces, mesh.positions.size(), groupEdges(mesh.faces));
  r.nonmanifold_edges = fa.nonmanifold_edges;
  r.nonmanifold_vertices = fa.nonmanifold_vertices;
  if (fa.nonmanifold_edges == 0 && fa.nonmanifold_vertices == 0) return;
  r.split_vertices = splitFans(mesh, fa);
  FanAnalysis after = analyzeFans(mesh.faces, mesh.positions.size(), groupEdges(mesh.faces));
  if (after.nonmanifold_edges == 0) return;
  r.split_vertices += detachRemaining(mesh);
  // Detached faces may leave vertices with several fans behind.
  FanAnalysis last = analyzeFans(mesh.faces, mesh.positions.size(), groupEdges(mesh.faces));
  r.split_vertices += splitFans(mesh, last);
}

// Closed components (connected through shared vertices, every edge a manifold pair) with negative signed
// volume are wound inward: flip them. Volumes are taken about a vertex of the component, so far-from-origin
// meshes lose no precision.
size_t orientOutward(Mesh& mesh) {
  const size_t nv = mesh.positions.size();
  UnionFind components(nv);
  for (const Face& f : mesh.faces) {
    components.unite(f[0], f[1]);
    components.unite(f[1], f[2]);
  }
  std::vector<char> open(nv, 0);
  EdgeGroups groups = groupEdges(mesh.faces);
  for (size_t g = 0; g < groups.count(); ++g)
    if (!manifoldPair(mesh.faces, groups, g))
      open[components.find(heFrom(mesh.faces, groups.order[groups.start[g]]))] = 1;
  std::vector<double> volume(nv, 0);
  for (const Face& f : mesh.faces) {
    uint32_t root = components.find(f[0]);
    Vec3 o = mesh.positions[root];
    Vec3 a = mesh.positions[f[0]] - o, b = mesh.positions[f[1]] - o, c = mesh.positions[f[2]] - o;
    volume[root] += dot(a, cross(b, c));
  }
  std::vector<char> flip(nv, 0);
  size_t flipped = 0;
  for (uint32_t v = 0; v < nv; ++v)
    if (components.find(v) == v && !open[v] && volume[v] < 0) {
      flip[v] = 1;
      ++flipped;
    }
  if (!flipped) return 0;
  const bool uvs = mesh.corner_uvs.size() == mesh.faces.size() * 3;
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    if (flip[components.find(mesh.faces[f][0])]) {
      std::swap(mesh.faces[f][1], mesh.faces[f][2]);
      if (uvs) std::swap(mesh.corner_uvs[3 * f + 1], mesh.corner_uvs[3 * f + 2]);
    }
  return flipped;
}

}  // namespace

namespace detail {
Result<std::vector<char>> readFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return makeError(ErrorCode::Io, path + ": is a directory");
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) return makeError(ErrorCode::BadInput, path + ": cannot open: " + std::strerror(errno));
  std::vector<char> data;
  char buffer[1 << 16];
  size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) data.insert(data.end(), buffer, buffer + got);
  bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed) return makeError(ErrorCode::Io, path + ": read error");
  return data;
}
}  // namespace detail

Mesh cleanMesh(Mesh mesh, const LoadOptions& options, LoadReport* report) {
  LoadReport local;
  LoadReport& r = report ? *report : local;
  r.input_vertices = mesh.positions.size();
  r.input_faces = mesh.faces.size();
  // Per-corner UVs survive only when complete and finite.
  if (mesh.corner_uvs.size() != mesh.faces.size() * 3 ||
      !std::all_of(mesh.corner_uvs.begin(), mesh.corner_uvs.end(),
                   [](Vec2 t) { return std::isfinite(t.x) && std::isfinite(t.y); }))
    mesh.corner_uvs.clear();
  if (options.weld) r.welded_vertices = weld(mesh);
  // The manifold repair cannot represent a face with a repeated vertex, so it drops those even when
  // drop_degenerate is off.
  if (options.drop_degenerate || options.make_manifold)
    r.degenerate_faces = dropDegenerate(mesh, options.drop_degenerate);
  if (options.drop_duplicate) r.duplicate_faces = dropDuplicates(mesh);
  if (options.drop_unreferenced) r.unreferenced_vertices = dropUnreferenced(mesh);
  if (options.make_manifold) makeManifold(mesh, r);
  if (options.orient_outward) r.flipped_components = orientOutward(mesh);
  return mesh;
}

bool isMeshPath(const std::string& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".obj" || ext == ".ply" || ext == ".off" || ext == ".gltf" || ext == ".glb";
}

Result<std::string> sourceHash(const std::string& path) {
  auto bytes = detail::readFile(path);
  if (!bytes) return bytes.error();
  const std::string_view text(bytes->data(), bytes->size());
  uint64_t h = fnv1a64(text);
  if (lowerExtension(path) == ".gltf")
    for (const auto& [uri, file] : detail::gltfExternalBuffers(path, text)) {
      auto buffer = detail::readFile(file);
      if (!buffer) return makeError(buffer.error().code, path + ": buffer " + buffer.error().message);
      h = fnv1a64("\n" + uri + "\n", h);
      h = fnv1a64(std::string_view(buffer->data(), buffer->size()), h);
    }
  return "fnv1a64:" + hex64(h);
}

Result<Mesh> loadMesh(const std::string& path, const LoadOptions& options, LoadReport* report) {
  const std::string ext = lowerExtension(path);
  LoadReport local;
  LoadReport& r = report ? *report : local;
  r = LoadReport{};
  Result<Mesh> raw = makeError(ErrorCode::BadInput, path + ": unknown mesh format '" + ext + "'");
  if (ext == ".obj")
    raw = detail::readObj(path, r);
  else if (ext == ".ply")
    raw = detail::readPly(path, r);
  else if (ext == ".off")
    raw = detail::readOff(path, r);
  else if (ext == ".gltf" || ext == ".glb")
    raw = detail::readGltf(path, r);
  if (!raw) return raw;
  for (size_t v = 0; v < raw->positions.size(); ++v) {
    const Vec3& p = raw->positions[v];
    const std::string vertex = path + ": vertex " + std::to_string(v);
    if (!isFinite(p)) return makeError(ErrorCode::BadInput, vertex + " has a non-finite coordinate");
    if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > kMaxCoordinate)
      return makeError(ErrorCode::BadInput, vertex + " has a coordinate beyond ±1e18");
  }
  if (raw->faces.empty()) return makeError(ErrorCode::BadInput, path + ": no faces");
  const size_t polygons = r.polygons_triangulated;
  Mesh mesh = cleanMesh(std::move(raw.value()), options, &r);
  r.polygons_triangulated = polygons;
  if (mesh.faces.empty()) return makeError(ErrorCode::BadInput, path + ": no faces left after clean-up");
  mesh.source = path;
  return mesh;
}

Topology buildTopology(const Mesh& mesh) {
  const auto& faces = mesh.faces;
  const size_t nh = faces.size() * 3;
  Topology t;
  t.twin.assign(nh, Topology::kNone);
  EdgeGroups groups = groupEdges(faces);
  for (size_t g = 0; g < groups.count(); ++g) {
    assert(groups.size(g) <= 2 && "buildTopology: non-manifold edge");
    if (!manifoldPair(faces, groups, g)) continue;
    uint32_t h0 = groups.order[groups.start[g]], h1 = groups.order[groups.start[g] + 1];
    t.twin[h0] = h1;
    t.twin[h1] = h0;
  }
  // Outgoing halfedges per vertex in counter-clockwise fan order (h -> twin(prev(h))), starting at the
  // boundary halfedge (no twin) of a boundary vertex, or at the lowest halfedge of an interior vertex.
  const size_t nv = mesh.positions.size();
  t.vertex_offsets.assign(nv + 1, 0);
  for (uint32_t h = 0; h < nh; ++h) ++t.vertex_offsets[heFrom(faces, h) + 1];
  for (size_t v = 0; v < nv; ++v) t.vertex_offsets[v + 1] += t.vertex_offsets[v];
  t.vertex_halfedges.assign(nh, Topology::kNone);
  std::vector<uint32_t> start(nv, Topology::kNone);
  for (uint32_t h = 0; h < nh; ++h) {
    uint32_t v = heFrom(faces, h);
    if (start[v] == Topology::kNone || (t.twin[h] == Topology::kNone && t.twin[start[v]] != Topology::kNone))
      start[v] = h;
  }
  std::vector<uint32_t> fill(t.vertex_offsets.begin(), t.vertex_offsets.end() - 1);
  std::vector<char> placed(nh, 0);
  for (uint32_t v = 0; v < nv; ++v) {
    uint32_t h = start[v];
    while (h != Topology::kNone && !placed[h] && fill[v] < t.vertex_offsets[v + 1]) {
      placed[h] = 1;
      t.vertex_halfedges[fill[v]++] = h;
      uint32_t in = t.twin[Topology::prev(h)];
      h = in;
    }
  }
  // Anything a fan walk did not reach (only in non-manifold input) follows in halfedge order.
  for (uint32_t h = 0; h < nh; ++h)
    if (!placed[h]) {
      uint32_t v = heFrom(faces, h);
      t.vertex_halfedges[fill[v]++] = h;
    }
  return t;
}

bool validateTopology(const Mesh& mesh, const Topology& t, std::string* why) {
  auto fail = [&](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  const auto& faces = mesh.faces;
  const size_t nh = faces.size() * 3, nv = mesh.positions.size();
  if (t.twin.size() != nh) return fail("twin has the wrong size");
  for (const Face& f : faces)
    for (uint32_t v : f)
      if (v >= nv) return fail("face index out of range");
  for (uint32_t h = 0; h < nh; ++h) {
    if (heFrom(faces, h) == heTo(faces, h)) return fail("halfedge " + std::to_string(h) + " is a loop");
    uint32_t o = t.twin[h];
    if (o == Topology::kNone) continue;
    if (o >= nh || t.twin[o] != h) return fail("twin of halfedge " + std::to_string(h) + " is not mutual");
    if (heFrom(faces, o) != heTo(faces, h) || heTo(faces, o) != heFrom(faces, h))
      return fail("twin of halfedge " + std::to_string(h) + " is not opposite");
  }
  EdgeGroups groups = groupEdges(faces);
  for (size_t g = 0; g < groups.count(); ++g) {
    uint32_t h0 = groups.order[groups.start[g]];
    if (groups.size(g) > 2) return fail("edge of halfedge " + std::to_string(h0) + " has more than two faces");
    if (groups.size(g) == 2 && t.twin[h0] != groups.order[groups.start[g] + 1])
      return fail("halfedges sharing the edge of " + std::to_string(h0) + " are not twins");
  }
  if (t.vertex_offsets.size() != nv + 1 || t.vertex_halfedges.size() != nh || t.vertex_offsets[nv] != nh)
    return fail("vertex offsets have the wrong size");
  std::vector<char> listed(nh, 0);
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t begin = t.vertex_offsets[v], end = t.vertex_offsets[v + 1];
    if (begin > end) return fail("vertex offsets decrease");
    for (uint32_t i = begin; i < end; ++i) {
      uint32_t h = t.vertex_halfedges[i];
      if (h >= nh || heFrom(faces, h) != v || listed[h])
        return fail("outgoing halfedges of vertex " + std::to_string(v) + " are wrong");
      listed[h] = 1;
    }
    if (begin == end) continue;
    // A single fan: the counter-clockwise walk from the first halfedge reaches every outgoing halfedge.
    size_t steps = 0;
    uint32_t h = t.vertex_halfedges[begin];
    do {
      ++steps;
      h = t.twin[Topology::prev(h)];
    } while (h != Topology::kNone && h != t.vertex_halfedges[begin] && steps <= end - begin);
    if (steps != end - begin) return fail("vertex " + std::to_string(v) + " has more than one fan");
    if (h == Topology::kNone && t.twin[t.vertex_halfedges[begin]] != Topology::kNone)
      return fail("fan of vertex " + std::to_string(v) + " does not start at its boundary");
  }
  return true;
}

MeshStats measureMesh(const Mesh& mesh) {
  MeshStats s;
  const auto& faces = mesh.faces;
  const size_t nv = mesh.positions.size();
  s.vertices = nv;
  s.faces = faces.size();
  for (Vec3 p : mesh.positions) s.bbox.add(p);
  for (const Face& f : faces) {
    Vec3 a = mesh.positions[f[0]], b = mesh.positions[f[1]], c = mesh.positions[f[2]];
    s.area += 0.5 * length(cross(b - a, c - a));
  }
  EdgeGroups groups = groupEdges(faces);
  s.edges = groups.count();
  UnionFind components(nv), loops(nv);
  std::vector<char> referenced(nv, 0), on_boundary(nv, 0);
  for (const Face& f : faces) {
    components.unite(f[0], f[1]);
    components.unite(f[1], f[2]);
    for (uint32_t v : f) referenced[v] = 1;
  }
  std::vector<uint32_t> boundary_edges;  // first halfedge of each boundary edge
  for (size_t g = 0; g < groups.count(); ++g) {
    if (groups.size(g) != 1) continue;
    uint32_t h = groups.order[groups.start[g]];
    uint32_t a = heFrom(faces, h), b = heTo(faces, h);
    loops.unite(a, b);
    on_boundary[a] = on_boundary[b] = 1;
    boundary_edges.push_back(h);
  }
  s.boundary_edges = boundary_edges.size();
  // Per component (indexed by its root): V, E, F and boundary loops. Euler characteristic and genus count
  // only vertices some face uses, so isolated vertices do not pose as components.
  std::vector<long> cv(nv, 0), ce(nv, 0), cf(nv, 0), cb(nv, 0);
  size_t referenced_count = 0;
  for (uint32_t v = 0; v < nv; ++v) {
    if (!referenced[v]) continue;
    ++referenced_count;
    uint32_t root = components.find(v);
    ++cv[root];
    if (root == v) ++s.components;
    if (on_boundary[v] && loops.find(v) == v) {
      ++cb[root];
      ++s.boundary_loops;
    }
  }
  for (const Face& f : faces) ++cf[components.find(f[0])];
  for (size_t g = 0; g < groups.count(); ++g) ++ce[components.find(heFrom(faces, groups.order[groups.start[g]]))];
  s.euler = long(referenced_count) - long(s.edges) + long(s.faces);
  for (uint32_t v = 0; v < nv; ++v)
    if (referenced[v] && components.find(v) == v) s.genus += (2 - (cv[v] - ce[v] + cf[v]) - cb[v]) / 2;
  FanAnalysis fa = analyzeFans(faces, nv, groups);
  s.nonmanifold_edges = fa.nonmanifold_edges;
  s.nonmanifold_vertices = fa.nonmanifold_vertices;
  return s;
}

std::vector<Vec3> vertexNormals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.positions.size());
  for (const Face& f : mesh.faces) {
    Vec3 a = mesh.positions[f[0]], b = mesh.positions[f[1]], c = mesh.positions[f[2]];
    Vec3 n = cross(b - a, c - a);  // twice the area times the unit normal
    for (uint32_t v : f) normals[v] += n;
  }
  for (Vec3& n : normals) n = normalize(n);
  return normals;
}

std::vector<Vec3> angleWeightedNormals(const Mesh& mesh) {
  std::vector<Vec3> normals(mesh.positions.size());
  for (const Face& f : mesh.faces) {
    const Vec3 n =
        normalize(cross(mesh.positions[f[1]] - mesh.positions[f[0]], mesh.positions[f[2]] - mesh.positions[f[0]]));
    if (!(length2(n) > 0)) continue;
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = mesh.positions[f[k]];
      const Vec3 a = normalize(mesh.positions[f[(k + 1) % 3]] - p), b = normalize(mesh.positions[f[(k + 2) % 3]] - p);
      normals[f[k]] += n * std::acos(std::clamp(dot(a, b), -1.0, 1.0));
    }
  }
  for (Vec3& n : normals) n = normalize(n);
  return normals;
}

}  // namespace mcgim
