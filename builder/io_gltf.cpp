// glTF 2.0 / GLB reader on tinygltf: every triangle primitive (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) of
// every mesh instanced by the nodes of the default scene (all meshes, untransformed, when there is no
// scene), node transforms applied (winding flipped under mirroring). TEXCOORD_0 becomes per-corner UVs when
// every primitive has it; the base-colour texture of the first textured material is kept as a resolved path
// (external image) or as its encoded bytes (GLB buffer view or data URI). Every accessor is bounds-checked
// against its buffer view and buffer before it is read.
#include <tiny_gltf.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "mesh.h"

namespace mcgim::detail {
namespace {

// Keeps the encoded bytes instead of decoding: the texture stage decodes what it needs.
bool keepEncodedImage(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (bytes && size > 0) image->image.assign(bytes, bytes + size);
  return true;
}

// glTF URIs are percent-encoded (RFC 3986); file names are not.
std::string decodeUri(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    auto hex = [](char c) {
      return c >= '0' && c <= '9'   ? c - '0'
             : c >= 'a' && c <= 'f' ? c - 'a' + 10
             : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                    : -1;
    };
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out += char(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it

Mat4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 c{};
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[k * 4 + row] * b[col * 4 + k];
      c[col * 4 + row] = s;
    }
  return c;
}

Mat4 localTransform(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    Mat4 m;
    std::copy(node.matrix.begin(), node.matrix.end(), m.begin());
    return m;
  }
  Mat4 t = identity(), r = identity(), s = identity();
  if (node.translation.size() == 3)
    for (int i = 0; i < 3; ++i) t[12 + i] = node.translation[size_t(i)];
  if (node.rotation.size() == 4) {
    double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
    r = {1 - 2 * (y * y + z * z),
         2 * (x * y + z * w),
         2 * (x * z - y * w),
         0,
         2 * (x * y - z * w),
         1 - 2 * (x * x + z * z),
         2 * (y * z + x * w),
         0,
         2 * (x * z + y * w),
         2 * (y * z - x * w),
         1 - 2 * (x * x + y * y),
         0,
         0,
         0,
         0,
         1};
  }
  if (node.scale.size() == 3)
    for (int i = 0; i < 3; ++i) s[size_t(i * 5)] = node.scale[size_t(i)];
  return multiply(t, multiply(r, s));
}

Vec3 apply(const Mat4& m, Vec3 p) {
  return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
          m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

double det3(const Mat4& m) {
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) + m[8] * (m[1] * m[6] - m[5] * m[2]);
}

class Reader {
 public:
  Reader(const std::string& path, const tinygltf::Model& model) : path_(path), model_(model) {}

  Error bad(const std::string& what) const { return makeError(ErrorCode::BadInput, path_ + ": " + what); }

  // The accessor's elements as doubles, `components` per element (float or normalized integer data for
  // attributes, unsigned integers for indices).
  Result<std::vector<double>> read(int index, int components, bool indices) const {
    const std::string name = "accessor " + std::to_string(index);
    if (index < 0 || size_t(index) >= model_.accessors.size()) return bad(name + " does not exist");
    const tinygltf::Accessor& a = model_.accessors[size_t(index)];
    if (a.sparse.isSparse) return bad(name + " is sparse (not supported)");
    int type_components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    if (type_components != components) return bad(name + " has the wrong type");
    int component_size = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    if (component_size <= 0) return bad(name + " has an invalid component type");
    const bool is_float = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (indices) {
      if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        return bad(name + ": indices must be unsigned integers");
    } else if (!is_float && !a.normalized) {
      return bad(name + ": attribute must be float or normalized integers");
    }
    if (a.bufferView < 0 || size_t(a.bufferView) >= model_.bufferViews.size())
      return bad(name + " has no valid buffer view");
    const tinygltf::BufferView& view = model_.bufferViews[size_t(a.bufferView)];
    if (view.buffer < 0 || size_t(view.buffer) >= model_.buffers.size())
      return bad(name + ": buffer view has no valid buffer");
    const std::vector<unsigned char>& buffer = model_.buffers[size_t(view.buffer)].data;
    const uint64_t element = uint64_t(component_size) * uint64_t(components);
    const uint64_t stride = view.byteStride ? view.byteStride : element;
    const uint64_t view_end = uint64_t(view.byteOffset) + uint64_t(view.byteLength);
    if (view_end > buffer.size() || view_end < view.byteOffset) return bad(name + ": buffer view exceeds its buffer");
    const uint64_t start = uint64_t(view.byteOffset) + uint64_t(a.byteOffset);
    if (a.count > 0 && (stride < element || a.count > view_end / stride + 1 ||
                        start + stride * (uint64_t(a.count) - 1) + element > view_end))
      return bad(name + ": " + std::to_string(a.count) + " elements exceed the buffer view");
    std::vector<double> out(size_t(a.count) * size_t(components));
    for (size_t i = 0; i < a.count; ++i) {
      const unsigned char* p = buffer.data() + start + stride * i;
      for (int c = 0; c < components; ++c)
        out[i * size_t(components) + size_t(c)] = component(p + c * component_size, a);
    }
    return out;
  }

 private:
  static double component(const unsigned char* p, const tinygltf::Accessor& a) {
    auto load = [&](auto v) {
      std::memcpy(&v, p, sizeof v);
      return v;
    };
    switch (a.componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT:
        return double(load(float{}));
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
        double v = double(load(uint8_t{}));
        return a.normalized ? v / 255.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE:
        return std::max(double(load(int8_t{})) / 127.0, -1.0);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        double v = double(load(uint16_t{}));
        return a.normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT:
        return std::max(double(load(int16_t{})) / 32767.0, -1.0);
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        return double(load(uint32_t{}));
      default:
        return std::numeric_limits<double>::quiet_NaN();
    }
  }

  const std::string& path_;
  const tinygltf::Model& model_;
};

// The file through tinygltf into `model` (GLB by the .glb extension, else glTF), images kept encoded;
// tinygltf's error made one line.
Status loadModel(const std::string& path, tinygltf::Model& model) {
  auto bad = [&](const std::string& what) { return makeError(ErrorCode::BadInput, path + ": " + what); };
  {
    std::FILE* probe = std::fopen(path.c_str(), "rb");
    if (!probe) return makeError(ErrorCode::BadInput, path + ": cannot open: " + std::strerror(errno));
    std::fclose(probe);
  }
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keepEncodedImage, nullptr);
  std::string err, warn;
  bool ok = ext == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                          : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    for (char& c : err)
      if (c == '\n' || c == '\r') c = ' ';
    while (!err.empty() && err.back() == ' ') err.pop_back();
    return bad(err.empty() ? "cannot parse glTF" : err);
  }
  return okStatus();
}

using Instances = std::vector<std::pair<int, Mat4>>;  // (mesh, world transform)

// The mesh instances in scene order: the default scene's nodes depth-first, or every mesh untransformed when
// there is no scene.
Result<Instances> meshInstances(const Reader& reader, const tinygltf::Model& model) {
  Instances instances;
  if (model.scenes.empty()) {
    for (size_t m = 0; m < model.meshes.size(); ++m) instances.push_back({int(m), identity()});
    return instances;
  }
  int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (size_t(scene) >= model.scenes.size()) return reader.bad("default scene does not exist");
  // Depth-first with an explicit stack; a node visited twice means a cycle (glTF nodes form a forest).
  std::vector<char> visited(model.nodes.size(), 0);
  std::vector<std::pair<int, Mat4>> stack;
  const auto& roots = model.scenes[size_t(scene)].nodes;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, identity()});
  while (!stack.empty()) {
    auto [n, parent] = stack.back();
    stack.pop_back();
    if (n < 0 || size_t(n) >= model.nodes.size()) return reader.bad("node " + std::to_string(n) + " does not exist");
    if (visited[size_t(n)])
      return reader.bad("node " + std::to_string(n) + " is reached twice (cycle or shared child)");
    visited[size_t(n)] = 1;
    const tinygltf::Node& node = model.nodes[size_t(n)];
    Mat4 world = multiply(parent, localTransform(node));
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= model.meshes.size())
        return reader.bad("node " + std::to_string(n) + " names a missing mesh");
      instances.push_back({node.mesh, world});
    }
    for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back({*it, world});
  }
  return instances;
}

// The mesh the primitives build so far.
struct GltfMeshState {
  Mesh mesh;
  bool all_uvs = true;        // every primitive so far had TEXCOORD_0
  int texture_material = -1;  // the first material with a base-colour texture
};

// A primitive's positions (accessor `accessor`) under `world`, each finite, appended to mesh.positions;
// their count.
Result<size_t> appendPositions(const Reader& reader, int accessor, const Mat4& world, Mesh& mesh) {
  auto positions = reader.read(accessor, 3, false);
  if (!positions) return positions.error();
  const size_t nv = positions->size() / 3;
  if (mesh.positions.size() + nv > 0xFFFFFFFEull) return reader.bad("too many vertices");
  const uint32_t base = uint32_t(mesh.positions.size());
  for (size_t v = 0; v < nv; ++v) {
    Vec3 p = apply(world, {(*positions)[3 * v], (*positions)[3 * v + 1], (*positions)[3 * v + 2]});
    if (!isFinite(p)) return reader.bad("vertex " + std::to_string(base + v) + " has a non-finite coordinate");
    mesh.positions.push_back(p);
  }
  return nv;
}

// A primitive's TEXCOORD_0 (u v per vertex, nv vertices); empty, and all_uvs false, without one.
Result<std::vector<double>> readUvs(const Reader& reader, const tinygltf::Primitive& prim, size_t nv, bool& all_uvs) {
  std::vector<double> uvs;
  auto uv_it = prim.attributes.find("TEXCOORD_0");
  if (uv_it != prim.attributes.end()) {
    auto read_uvs = reader.read(uv_it->second, 2, false);
    if (!read_uvs) return read_uvs.error();
    if (read_uvs->size() / 2 != nv) return reader.bad("TEXCOORD_0 and POSITION counts differ");
    uvs = std::move(read_uvs.value());
  } else {
    all_uvs = false;
  }
  return uvs;
}

// A primitive's vertex indices, each below nv; 0 to nv - 1 without an index accessor.
Result<std::vector<uint32_t>> readIndices(const Reader& reader, const tinygltf::Primitive& prim, size_t nv) {
  std::vector<uint32_t> index;
  if (prim.indices >= 0) {
    auto read_indices = reader.read(prim.indices, 1, true);
    if (!read_indices) return read_indices.error();
    index.reserve(read_indices->size());
    for (double i : *read_indices) {
      if (i >= double(nv))
        return reader.bad("index " + std::to_string(uint64_t(i)) + " out of range (" + std::to_string(nv) +
                          " vertices)");
      index.push_back(uint32_t(i));
    }
  } else {
    index.resize(nv);
    for (size_t i = 0; i < nv; ++i) index[i] = uint32_t(i);
  }
  return index;
}

using Triangles = std::vector<std::array<uint32_t, 3>>;

// The triangles of a TRIANGLES, TRIANGLE_STRIP (winding alternating) or TRIANGLE_FAN index list.
Result<Triangles> triangulate(const Reader& reader, int mode, const std::vector<uint32_t>& index) {
  Triangles tris;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (index.size() % 3) return reader.bad("TRIANGLES primitive with " + std::to_string(index.size()) + " indices");
    for (size_t i = 0; i + 2 < index.size(); i += 3) tris.push_back({index[i], index[i + 1], index[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (size_t i = 2; i < index.size(); ++i)
      tris.push_back(i % 2 ? std::array{index[i - 1], index[i - 2], index[i]}
                           : std::array{index[i - 2], index[i - 1], index[i]});
  } else {
    for (size_t i = 2; i < index.size(); ++i) tris.push_back({index[0], index[i - 1], index[i]});
  }
  return tris;
}

// One primitive of an instance under `world` into the mesh: its vertices, triangles (winding flipped when
// mirrored) and per-corner UVs; primitives of other modes than triangles are skipped.
Status addPrimitive(const Reader& reader, const tinygltf::Model& model, const tinygltf::Primitive& prim,
                    const Mat4& world, bool mirrored, GltfMeshState& s) {
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
    return okStatus();
  auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) return reader.bad("primitive without POSITION");
  const uint32_t base = uint32_t(s.mesh.positions.size());
  auto nv = appendPositions(reader, pos_it->second, world, s.mesh);
  if (!nv) return nv.error();
  auto uvs = readUvs(reader, prim, *nv, s.all_uvs);
  if (!uvs) return uvs.error();
  auto index = readIndices(reader, prim, *nv);
  if (!index) return index.error();
  auto tris = triangulate(reader, mode, *index);
  if (!tris) return tris.error();
  for (auto t : *tris) {
    if (mirrored) std::swap(t[1], t[2]);
    s.mesh.faces.push_back({base + t[0], base + t[1], base + t[2]});
    if (!uvs->empty())
      for (uint32_t v : t) s.mesh.corner_uvs.push_back({(*uvs)[2 * v], (*uvs)[2 * v + 1]});
  }
  if (s.texture_material < 0 && prim.material >= 0 && size_t(prim.material) < model.materials.size() &&
      model.materials[size_t(prim.material)].pbrMetallicRoughness.baseColorTexture.index >= 0)
    s.texture_material = prim.material;
  return okStatus();
}

// The base-colour texture of material `material`, where it names an image: an external image's path,
// resolved against the file's folder, else the image's encoded bytes (GLB buffer view or data URI).
void keepTexture(const std::string& path, const tinygltf::Model& model, int material, Mesh& mesh) {
  int tex = model.materials[size_t(material)].pbrMetallicRoughness.baseColorTexture.index;
  if (size_t(tex) >= model.textures.size()) return;
  int source = model.textures[size_t(tex)].source;
  if (source < 0 || size_t(source) >= model.images.size()) return;
  const tinygltf::Image& image = model.images[size_t(source)];
  if (!image.uri.empty() && image.uri.rfind("data:", 0) != 0)
    mesh.texture_path = (std::filesystem::path(path).parent_path() / decodeUri(image.uri)).string();
  else
    mesh.texture_data = image.image;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> gltfExternalBuffers(const std::string& path, std::string_view text) {
  std::vector<std::pair<std::string, std::string>> found;
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!doc.is_object()) return found;
  const auto buffers = doc.find("buffers");
  if (buffers == doc.end() || !buffers->is_array()) return found;
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  for (const nlohmann::json& buffer : *buffers) {
    if (!buffer.is_object()) continue;
    const auto uri = buffer.find("uri");
    if (uri == buffer.end() || !uri->is_string()) continue;
    const std::string written = uri->get<std::string>();
    if (written.starts_with("data:")) continue;
    found.emplace_back(written, (folder / decodeUri(written)).string());
  }
  return found;
}

Result<Mesh> readGltf(const std::string& path, LoadReport& report) {
  tinygltf::Model model;
  if (Status loaded = loadModel(path, model); !loaded) return loaded.error();
  Reader reader(path, model);
  auto instances = meshInstances(reader, model);
  if (!instances) return instances.error();
  GltfMeshState s;
  for (const auto& [mesh_index, world] : *instances) {
    const bool mirrored = det3(world) < 0;
    for (const tinygltf::Primitive& prim : model.meshes[size_t(mesh_index)].primitives)
      if (Status added = addPrimitive(reader, model, prim, world, mirrored, s); !added) return added.error();
  }
  if (!s.all_uvs || s.mesh.corner_uvs.size() != s.mesh.faces.size() * 3) s.mesh.corner_uvs.clear();
  if (s.texture_material >= 0) keepTexture(path, model, s.texture_material, s.mesh);
  report.input_vertices = s.mesh.positions.size();
  report.input_faces = s.mesh.faces.size();
  s.mesh.source = path;
  return std::move(s.mesh);
}

}  // namespace mcgim::detail
