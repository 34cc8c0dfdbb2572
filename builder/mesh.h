// Triangle meshes as flat index arrays, their loaders and clean-up, halfedge connectivity and statistics.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common.h"

namespace mcgim {

using Face = std::array<uint32_t, 3>;

struct Mesh {
  std::vector<Vec3> positions;
  std::vector<Face> faces;  // counter-clockwise seen from outside
  // Optional per-corner texture coordinates: empty, or 3 per face in the order of `faces`. Kept through
  // welding, so UV seams do not split the surface.
  std::vector<Vec2> corner_uvs;
  std::string texture_path;                 // image referenced by the material, resolved to a path, or empty
  std::vector<unsigned char> texture_data;  // encoded image embedded in the file (GLB), or empty
  std::string source;                       // the file it was loaded from, or a generator's name
};

struct LoadOptions {
  bool weld = true;               // merge vertices with identical positions (exact equality)
  bool drop_unreferenced = true;  // remove vertices no face uses
  bool drop_degenerate = true;    // remove faces with a repeated vertex or zero area (twice the area at most
                                  // 1e-12 times the longest edge squared: exactly flat corners, any scale)
  bool drop_duplicate = true;     // remove faces with the same vertex set as an earlier face
  bool make_manifold = true;      // split non-manifold edges and vertices; also drops faces with a repeated
                                  // vertex (counted as degenerate), which no halfedge structure can hold
  bool orient_outward = true;     // flip every closed, consistently wound component whose signed volume is
                                  // negative, so closed surfaces are counter-clockwise seen from outside
};

// What clean-up did, step by step (every count is of the step's own input).
struct LoadReport {
  size_t input_vertices = 0;
  size_t input_faces = 0;            // after fan triangulation
  size_t polygons_triangulated = 0;  // input polygons with more than 3 sides
  size_t welded_vertices = 0;        // vertices removed by welding
  size_t unreferenced_vertices = 0;
  size_t degenerate_faces = 0;
  size_t duplicate_faces = 0;
  size_t nonmanifold_edges = 0;     // edges with more than two faces, or two faces of opposite winding
  size_t nonmanifold_vertices = 0;  // vertices whose faces form more than one fan (faces sharing any edge,
                                    // manifold or not, count as one fan)
  size_t split_vertices = 0;        // vertices added by the manifold repair: one copy per extra fan, fans
                                    // joined only across manifold edges (so non-manifold edges are cut)
  size_t flipped_components = 0;    // closed components that were wound inward (orient_outward)
};

// Loads OBJ, PLY (ascii, binary of either endianness), OFF, glTF/GLB by extension and cleans it up.
// Errors: ErrorCode::BadInput with "PATH: problem" (a file that cannot be opened is bad input too: exit code 2).
Result<Mesh> loadMesh(const std::string& path, const LoadOptions& options = {}, LoadReport* report = nullptr);

// True for the extensions loadMesh reads: .obj .ply .off .gltf .glb, in any case.
bool isMeshPath(const std::string& path);

// What a build's output depends on of a mesh file's content, as "fnv1a64:" and 16 hexadecimal digits: the
// FNV-1a 64 hash of its bytes and, for a .gltf, of each external buffer it names after them ('\n', the URI as
// written, '\n', the buffer's bytes), so that an edited .bin changes it too. Images are left out (a build
// reads no texture). Meant for change detection, not against a deliberate collision. Errors: those of reading
// the file or a buffer ("PATH: cannot open: ...").
Result<std::string> sourceHash(const std::string& path);

// The clean-up of loadMesh on a mesh already in memory (positions must be finite).
Mesh cleanMesh(Mesh mesh, const LoadOptions& options = {}, LoadReport* report = nullptr);

// Halfedge connectivity of a manifold triangle mesh. Halfedge h = 3*f + k runs from faces[f][k] to
// faces[f][(k+1)%3]; its twin runs the other way in the neighbouring face, or is kNone on a boundary.
struct Topology {
  static constexpr uint32_t kNone = 0xFFFFFFFFu;
  std::vector<uint32_t> twin;              // per halfedge
  std::vector<uint32_t> vertex_offsets;    // vertices+1 offsets into vertex_halfedges
  std::vector<uint32_t> vertex_halfedges;  // outgoing halfedges of each vertex, counter-clockwise
                                           // (h -> twin(prev(h))), starting at the boundary halfedge of a
                                           // boundary vertex, else at the vertex's lowest halfedge
  static uint32_t face(uint32_t h) { return h / 3; }
  static uint32_t next(uint32_t h) { return h % 3 == 2 ? h - 2 : h + 1; }
  static uint32_t prev(uint32_t h) { return h % 3 == 0 ? h + 2 : h - 1; }
  static uint32_t from(const Mesh& m, uint32_t h) { return m.faces[h / 3][h % 3]; }
  static uint32_t to(const Mesh& m, uint32_t h) { return m.faces[h / 3][(h % 3 + 1) % 3]; }
};

// Requires a manifold mesh (cleanMesh's output); asserts otherwise.
Topology buildTopology(const Mesh& mesh);
// Invariant check for tests: twins are mutual and opposite, every vertex has a single fan.
bool validateTopology(const Mesh& mesh, const Topology& topology, std::string* why = nullptr);

struct MeshStats {
  size_t vertices = 0, faces = 0, edges = 0;
  size_t components = 0;  // connected through shared vertices
  size_t boundary_edges = 0;
  size_t boundary_loops = 0;
  size_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  long euler = 0;  // V - E + F, V counting only vertices some face uses
  long genus = 0;  // sum over components of (2 - chi_c - b_c) / 2
  Box3 bbox;
  double area = 0;
};
MeshStats measureMesh(const Mesh& mesh);

// Area-weighted unit vertex normals (zero for isolated vertices).
std::vector<Vec3> vertexNormals(const Mesh& mesh);
// Unit vertex normals weighting each face's unit normal by its angle at the vertex (Thürmer and Wüthrich;
// Hoppe's MeshDistance default); faces without area add nothing; zero for isolated vertices.
std::vector<Vec3> angleWeightedNormals(const Mesh& mesh);

// Format readers behind loadMesh: parse, validate indices and coordinates, fan-triangulate, fill the
// report's input counts; no clean-up. Exposed for tests and benchmarks of the parsers alone.
namespace detail {
Result<Mesh> readObj(const std::string& path, LoadReport& report);
Result<Mesh> readPly(const std::string& path, LoadReport& report);
Result<Mesh> readOff(const std::string& path, LoadReport& report);
Result<Mesh> readGltf(const std::string& path, LoadReport& report);  // .gltf and .glb
// Whole file into memory; ErrorCode::Io "PATH: cannot open" when unreadable.
Result<std::vector<char>> readFile(const std::string& path);
// The external buffers the glTF JSON `text` of the file `path` names, in order, each as {its URI as written, the
// file's path (percent-escapes decoded, relative to path's folder)}; data URIs are not files, and a `text` that
// is not a JSON object names none.
std::vector<std::pair<std::string, std::string>> gltfExternalBuffers(const std::string& path, std::string_view text);
}  // namespace detail

}  // namespace mcgim
