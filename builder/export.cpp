// Export of the §3 reconstruction (vertices = defined samples, triangles = the quad rule, §3 normals) to
// PLY, OBJ and glTF 2.0. glTF goes through tinygltf's writer; PLY and OBJ are written directly.
#include "export.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reconstruct.h"

namespace mcgim {

namespace {

enum class Format { Ply, Obj, Gltf, Glb, Unknown };

Format formatOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".ply") return Format::Ply;
  if (ext == ".obj") return Format::Obj;
  if (ext == ".gltf") return Format::Gltf;
  if (ext == ".glb") return Format::Glb;
  return Format::Unknown;
}

// The exported mesh: vertex v is sample `sample[v]`.
struct ExportMesh {
  std::vector<uint32_t> sample;
  std::vector<Float3> position, normal;
  std::vector<uint32_t> chart;
  std::vector<Face> triangles;
};

ExportMesh exportMesh(const GeometryImage& image) {
  const Reconstruction r = reconstruct(image);
  ExportMesh m;
  std::vector<uint32_t> vertex(image.size(), Topology::kNone);
  size_t used = 0;
  for (const Face& t : r.triangles)
    for (uint32_t s : t) {
      used += vertex[s] != 0;
      vertex[s] = 0;
    }
  m.sample.reserve(used);
  m.position.reserve(used);
  m.normal.reserve(used);
  m.chart.reserve(used);
  for (size_t s = 0; s < image.size(); ++s)
    if (vertex[s] == 0) {
      vertex[s] = uint32_t(m.sample.size());
      m.sample.push_back(uint32_t(s));
      m.position.push_back(image.position[s]);
      m.normal.push_back(r.normals[s]);
      m.chart.push_back(image.chart[s]);
    }
  m.triangles.reserve(r.triangles.size());
  for (const Face& t : r.triangles) m.triangles.push_back({vertex[t[0]], vertex[t[1]], vertex[t[2]]});
  // Zero §3 normals: area-weighted triangle normals of the vertex, else +z (glTF requires unit normals).
  std::vector<Vec3> fallback(m.sample.size());
  for (const Face& t : m.triangles) {
    auto p = [&](int k) {
      const Float3& q = m.position[t[k]];
      return Vec3{q[0], q[1], q[2]};
    };
    const Vec3 n = cross(p(1) - p(0), p(2) - p(0));
    for (uint32_t v : t) fallback[v] += n;
  }
  for (size_t v = 0; v < m.normal.size(); ++v) {
    const Float3& n = m.normal[v];
    if (n[0] != 0 || n[1] != 0 || n[2] != 0) continue;
    const Vec3 f = normalize(fallback[v]);
    m.normal[v] = length2(f) > 0 ? Float3{float(f.x), float(f.y), float(f.z)} : Float3{0, 0, 1};
  }
  return m;
}

void appendFloat(std::string& out, float v) {
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, res.ptr);
}

// Appends 4-byte values in little-endian byte order.
template <class T>
void appendLittleEndian(char*& out, T v) {
  static_assert(sizeof(T) == 4);
  uint32_t u;
  std::memcpy(&u, &v, 4);
  if constexpr (std::endian::native != std::endian::little) u = __builtin_bswap32(u);
  std::memcpy(out, &u, 4);
  out += 4;
}

std::string plyBytes(const GeometryImage& image, const ExportMesh& m) {
  std::string source = image.source;
  std::replace(source.begin(), source.end(), '\n', ' ');
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment mcgim reconstruction of " + source + "\n";
  out += "element vertex " + std::to_string(m.position.size()) + "\n";
  out += "property float x\nproperty float y\nproperty float z\n";
  out += "property float nx\nproperty float ny\nproperty float nz\n";
  out += "property uint chart\n";
  out += "element face " + std::to_string(m.triangles.size()) + "\n";
  out += "property list uchar uint vertex_indices\nend_header\n";
  const size_t header = out.size();
  out.resize(header + m.position.size() * 28 + m.triangles.size() * 13);
  char* p = out.data() + header;
  for (size_t v = 0; v < m.position.size(); ++v) {
    for (float c : m.position[v]) appendLittleEndian(p, c);
    for (float c : m.normal[v]) appendLittleEndian(p, c);
    appendLittleEndian(p, m.chart[v]);
  }
  for (const Face& t : m.triangles) {
    *p++ = 3;
    for (uint32_t i : t) appendLittleEndian(p, i);
  }
  assert(p == out.data() + out.size());
  return out;
}

std::string objBytes(const GeometryImage& image, const ExportMesh& m) {
  std::string source = image.source;
  std::replace(source.begin(), source.end(), '\n', ' ');
  std::string out = "# mcgim reconstruction of " + source + "\n";
  out.reserve(m.position.size() * 80 + m.triangles.size() * 40);
  auto line = [&](const char* tag, const Float3& p) {
    out += tag;
    for (float c : p) {
      out += ' ';
      appendFloat(out, c);
    }
    out += '\n';
  };
  for (const Float3& p : m.position) line("v", p);
  for (const Float3& n : m.normal) line("vn", n);
  for (const Face& t : m.triangles) {
    out += 'f';
    for (uint32_t i : t) {
      char buf[16];
      const auto res = std::to_chars(buf, buf + sizeof(buf), i + 1);
      out += ' ';
      out.append(buf, res.ptr);
      out += "//";
      out.append(buf, res.ptr);
    }
    out += '\n';
  }
  return out;
}

Result<std::string> gltfBytes(const GeometryImage& image, const ExportMesh& m, bool binary) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "mcgim";
  tinygltf::Buffer buffer;
  auto append = [&](const void* data, size_t bytes) {
    const size_t offset = buffer.data.size();
    buffer.data.resize(offset + bytes);
    std::memcpy(buffer.data.data() + offset, data, bytes);
    return offset;
  };
  auto addView = [&](const void* data, size_t bytes, int target) {
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = append(data, bytes);
    view.byteLength = bytes;
    view.target = target;
    model.bufferViews.push_back(view);
    return int(model.bufferViews.size() - 1);
  };
  auto addAccessor = [&](int view, int component, int type, size_t count) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.byteOffset = 0;
    a.componentType = component;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return int(model.accessors.size() - 1);
  };
  const size_t n = m.position.size();
  std::vector<float> chart(n);
  for (size_t v = 0; v < n; ++v) chart[v] = float(m.chart[v]);
  const int position = addAccessor(addView(m.position.data(), n * sizeof(Float3), TINYGLTF_TARGET_ARRAY_BUFFER),
                                   TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  const int normal = addAccessor(addView(m.normal.data(), n * sizeof(Float3), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  const int chart_accessor = addAccessor(addView(chart.data(), n * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, n);
  const int indices =
      addAccessor(addView(m.triangles.data(), m.triangles.size() * sizeof(Face), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, m.triangles.size() * 3);
  Float3 lo = m.position[0], hi = m.position[0];
  for (const Float3& p : m.position)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  model.accessors[size_t(position)].minValues = {lo[0], lo[1], lo[2]};
  model.accessors[size_t(position)].maxValues = {hi[0], hi[1], hi[2]};
  model.buffers.push_back(std::move(buffer));

  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = position;
  primitive.attributes["NORMAL"] = normal;
  primitive.attributes["_CHART"] = chart_accessor;
  primitive.indices = indices;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = "mcgim";
  mesh.primitives.push_back(primitive);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = image.source.empty() ? "mcgim" : image.source;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, stream, !binary, binary))
    return makeError(ErrorCode::Io, "glTF serialisation failed");
  return stream.str();
}

}  // namespace

bool isExportPath(const std::string& path) { return formatOf(path) != Format::Unknown; }

Status exportReconstruction(const GeometryImage& image, const std::string& path) {
  const Format format = formatOf(path);
  if (format == Format::Unknown)
    return makeError(ErrorCode::BadUsage, path + ": unknown export format (use .ply, .obj, .gltf or .glb)");
  if (image.position.size() != image.size() || image.chart.size() != image.size())
    return makeError(ErrorCode::Internal, path + ": geometry image arrays do not match its size");
  const ExportMesh m = exportMesh(image);
  if (m.triangles.empty()) return makeError(ErrorCode::BadInput, path + ": the reconstruction has no triangles");
  switch (format) {
    case Format::Ply:
      return writeFileAtomically(path, plyBytes(image, m));
    case Format::Obj:
      return writeFileAtomically(path, objBytes(image, m));
    case Format::Gltf:
    case Format::Glb: {
      Result<std::string> bytes = gltfBytes(image, m, format == Format::Glb);
      if (!bytes) return makeError(bytes.error().code, path + ": " + bytes.error().message);
      return writeFileAtomically(path, *bytes);
    }
    case Format::Unknown:
      break;
  }
  return makeError(ErrorCode::Internal, path + ": unreachable");
}

}  // namespace mcgim
