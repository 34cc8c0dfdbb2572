#include "scene.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <system_error>

#include "mcgim_file.h"
#include "mesh.h"

namespace mcgim {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A quaternion whose length is farther than this (relative) from 1 is refused rather than normalized.
constexpr double kUnitQuaternionTolerance = 1e-3;
// target − eye and up closer to parallel than this (the sine of their angle) are refused.
constexpr double kParallelSine = 1e-6;
constexpr double kMinFovDeg = 1, kMaxFovDeg = 170;
constexpr int64_t kMaxGridInstances = 10000;
constexpr double kGridSpacingFactor = 1.25;

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](char c) { return char(std::tolower(uint8_t(c))); });
  return ext;
}

// The scene file being parsed: its name for messages, its folder for relative paths.
struct SceneParser {
  std::string file;
  fs::path folder;
  // BadInput "FILE: KEY: why".
  Error bad(const std::string& key, const std::string& why) const {
    return makeError(ErrorCode::BadInput, file + ": " + key + ": " + why);
  }
};

// The key path of `key` inside `parent` ("" at the top level).
std::string child(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

// The member `key` of `object`, or null.
const json* member(const json& object, std::string_view key) {
  auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// Every key of `object` (at key path `where`) is one of `allowed`.
Status checkKeys(const SceneParser& p, const json& object, const std::string& where,
                 std::initializer_list<std::string_view> allowed) {
  for (auto it = object.begin(); it != object.end(); ++it)
    if (std::find(allowed.begin(), allowed.end(), it.key()) == allowed.end())
      return p.bad(child(where, it.key()), "unknown key");
  return okStatus();
}

// One finite number.
Result<double> number(const SceneParser& p, const json& value, const std::string& key) {
  if (!value.is_number()) return p.bad(key, "expected a number");
  const double v = value.get<double>();
  if (!std::isfinite(v)) return p.bad(key, "expected a finite number");
  return v;
}

// An array of exactly N finite numbers.
template <size_t N>
Result<std::array<double, N>> numbers(const SceneParser& p, const json& value, const std::string& key) {
  const std::string expected = "expected " + std::to_string(N) + " numbers";
  if (!value.is_array() || value.size() != N) return p.bad(key, expected);
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) {
    if (!value[i].is_number()) return p.bad(key, expected);
    out[i] = value[i].get<double>();
    if (!std::isfinite(out[i])) return p.bad(key, "expected " + std::to_string(N) + " finite numbers");
  }
  return out;
}

Result<Vec3> vec3(const SceneParser& p, const json& value, const std::string& key) {
  auto a = numbers<3>(p, value, key);
  if (!a) return a.error();
  return Vec3{(*a)[0], (*a)[1], (*a)[2]};
}

// The member `key` of `object` (at key path `where`) as 3 numbers: required when `fallback` is empty.
Result<Vec3> memberVec3(const SceneParser& p, const json& object, const std::string& where, std::string_view key,
                        std::optional<Vec3> fallback = std::nullopt) {
  const std::string path = child(where, std::string(key));
  const json* value = member(object, key);
  if (!value) {
    if (fallback) return *fallback;
    return p.bad(path, "missing (expected 3 numbers)");
  }
  return vec3(p, *value, path);
}

// The rotation at key path `key`: 4 numbers of length 1 (within kUnitQuaternionTolerance), normalized.
Result<std::array<double, 4>> unitQuaternion(const SceneParser& p, const json& value, const std::string& key) {
  auto q = numbers<4>(p, value, key);
  if (!q) return q.error();
  const double len = std::sqrt((*q)[0] * (*q)[0] + (*q)[1] * (*q)[1] + (*q)[2] * (*q)[2] + (*q)[3] * (*q)[3]);
  if (!(std::abs(len - 1) <= kUnitQuaternionTolerance)) {
    char text[64];
    std::snprintf(text, sizeof(text), "not a unit quaternion (length %.6g)", len);
    return p.bad(key, text);
  }
  for (double& c : *q) c /= len;
  return *q;
}

// An instance's translation, rotation and scale (defaults where absent).
Result<SceneTransform> parseTransform(const SceneParser& p, const json& object, const std::string& where) {
  SceneTransform t;
  auto translation = memberVec3(p, object, where, "translation", Vec3{0, 0, 0});
  if (!translation) return translation.error();
  t.translation = *translation;
  if (const json* value = member(object, "rotation")) {
    auto q = unitQuaternion(p, *value, where + ".rotation");
    if (!q) return q.error();
    t.rotation = *q;
  }
  if (const json* value = member(object, "scale")) {
    auto s = number(p, *value, where + ".scale");
    if (!s) return s.error();
    if (!(*s > 0)) return p.bad(where + ".scale", "expected a positive number");
    t.scale = *s;
  }
  return t;
}

// An instance's file: exactly one of "mcgim" and "mesh", of the right kind, existing; resolved against the
// scene file's folder and lexically normalized.
Result<SceneSource> parseSource(const SceneParser& p, const json& object, const std::string& where) {
  const json* mcgim = member(object, "mcgim");
  const json* mesh = member(object, "mesh");
  if (mcgim && mesh) return p.bad(where, "both mcgim and mesh (expected one)");
  if (!mcgim && !mesh) return p.bad(where, "expected mcgim or mesh");
  const SourceKind kind = mcgim ? SourceKind::Mcgim : SourceKind::Mesh;
  const std::string key = where + (mcgim ? ".mcgim" : ".mesh");
  const json& value = mcgim ? *mcgim : *mesh;
  if (!value.is_string() || value.get_ref<const std::string&>().empty()) return p.bad(key, "expected a file path");
  const std::string& text = value.get_ref<const std::string&>();
  if (isScenePath(text)) return p.bad(key, "a scene cannot be an instance of a scene: " + text);
  if (kind == SourceKind::Mcgim && !isMcgimPath(text))
    return p.bad(key, "expected an MCGIM file (.exr or .mcz): " + text);
  if (kind == SourceKind::Mesh && !isMeshPath(text))
    return p.bad(key, "expected a mesh file (.obj, .ply, .off, .gltf or .glb): " + text);
  fs::path resolved(text);
  if (resolved.is_relative()) resolved = p.folder / resolved;
  resolved = resolved.lexically_normal();
  std::error_code ec;
  const fs::file_status status = fs::status(resolved, ec);
  if (!fs::exists(status)) return p.bad(key, "no such file " + text);
  if (fs::is_directory(status)) return p.bad(key, "is a directory: " + text);
  return SceneSource{resolved.string(), kind};
}

// The index of `source` in scene.sources, added when new.
size_t sourceIndex(Scene& scene, const SceneSource& source) {
  for (size_t i = 0; i < scene.sources.size(); ++i)
    if (scene.sources[i].path == source.path && scene.sources[i].kind == source.kind) return i;
  scene.sources.push_back(source);
  return scene.sources.size() - 1;
}

Status parseInstances(const SceneParser& p, const json& root, Scene& scene) {
  const json* list = member(root, "instances");
  if (!list || !list->is_array() || list->empty()) return p.bad("instances", "expected a non-empty array");
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where = "instances[" + std::to_string(i) + "]";
    const json& item = (*list)[i];
    if (!item.is_object()) return p.bad(where, "expected an object");
    if (Status keys = checkKeys(p, item, where, {"mcgim", "mesh", "translation", "rotation", "scale"}); !keys)
      return keys;
    auto source = parseSource(p, item, where);
    if (!source) return source.error();
    auto transform = parseTransform(p, item, where);
    if (!transform) return transform.error();
    scene.instances.push_back({sourceIndex(scene, *source), *transform});
  }
  return okStatus();
}

Result<SceneCamera> parseCamera(const SceneParser& p, const json& value) {
  if (!value.is_object()) return p.bad("camera", "expected an object");
  if (Status keys = checkKeys(p, value, "camera", {"eye", "target", "up", "fov"}); !keys) return keys.error();
  SceneCamera camera;
  auto eye = memberVec3(p, value, "camera", "eye");
  if (!eye) return eye.error();
  auto target = memberVec3(p, value, "camera", "target");
  if (!target) return target.error();
  auto up = memberVec3(p, value, "camera", "up", camera.up);
  if (!up) return up.error();
  camera.eye = *eye;
  camera.target = *target;
  camera.up = *up;
  const Vec3 view = camera.target - camera.eye;
  if (camera.eye == camera.target) return p.bad("camera.target", "equal to camera.eye");
  if (!isFinite(view)) return p.bad("camera.target", "too far from camera.eye");
  if (length2(camera.up) == 0) return p.bad("camera.up", "expected a nonzero vector");
  if (length(cross(normalize(camera.up), normalize(view))) < kParallelSine)
    return p.bad("camera.up", "parallel to target - eye");
  if (const json* fov = member(value, "fov")) {
    auto degrees = number(p, *fov, "camera.fov");
    if (!degrees) return degrees.error();
    if (!(*degrees >= kMinFovDeg && *degrees <= kMaxFovDeg)) return p.bad("camera.fov", "expected degrees in [1, 170]");
    camera.fov_deg = *degrees;
  }
  return camera;
}

// The parsed document as a scene (every check but the JSON syntax).
Result<Scene> parseRoot(const SceneParser& p, const json& root) {
  if (!root.is_object()) return makeError(ErrorCode::BadInput, p.file + ": expected a JSON object");
  if (Status keys = checkKeys(p, root, "", {"instances", "camera"}); !keys) return keys.error();
  Scene scene;
  scene.path = p.file;
  if (Status instances = parseInstances(p, root, scene); !instances) return instances.error();
  if (const json* value = member(root, "camera")) {
    auto camera = parseCamera(p, *value);
    if (!camera) return camera.error();
    scene.camera = *camera;
  }
  return scene;
}

// nlohmann's exception text without its "[json.exception.KIND.N] " prefix.
std::string parserMessage(const char* what) {
  std::string text(what);
  if (text.starts_with("[json.exception.")) {
    const size_t end = text.find("] ");
    if (end != std::string::npos) text = text.substr(end + 2);
  }
  return text;
}

}  // namespace

Vec3 SceneTransform::rotate(Vec3 v) const {
  const Vec3 q{rotation[0], rotation[1], rotation[2]};
  const double w = rotation[3];
  const Vec3 t = 2.0 * cross(q, v);
  return v + w * t + cross(q, t);
}

Vec3 SceneTransform::apply(Vec3 p) const { return rotate(scale * p) + translation; }

bool isScenePath(const std::string& path) { return lowerExtension(path) == ".json"; }

Result<Scene> parseScene(std::string_view json_text, const std::string& path) {
  const SceneParser p{path, fs::path(path).parent_path()};
  json root;
  try {
    root = json::parse(json_text.begin(), json_text.end());
  } catch (const json::exception& e) {
    return makeError(ErrorCode::BadInput, path + ": not JSON: " + parserMessage(e.what()));
  }
  try {
    return parseRoot(p, root);
  } catch (const json::exception& e) {
    return makeError(ErrorCode::BadInput, path + ": " + parserMessage(e.what()));
  }
}

Result<Scene> readScene(const std::string& path) {
  auto bytes = detail::readFile(path);
  if (!bytes) return bytes.error();
  return parseScene(std::string_view(bytes->data(), bytes->size()), path);
}

namespace {

// The axis (0, 1, 2) `up` points along, either sign, or -1 when it is not an axis-aligned unit vector.
int upAxis(Vec3 up) {
  for (int a = 0; a < 3; ++a)
    if (std::abs(up[a]) == 1 && up[(a + 1) % 3] == 0 && up[(a + 2) % 3] == 0) return a;
  return -1;
}

// A whole number of at most 9 digits, at least 1.
std::optional<int> positiveInteger(std::string_view text) {
  if (text.empty() || text.size() > 9) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  int value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  if (value < 1) return std::nullopt;
  return value;
}

void logLine(FILE* log, const std::string& line) {
  if (log) std::fprintf(log, "%s\n", line.c_str());
}

// `e` with its message starting with `path` (prefixed unless it already does).
Error naming(Error e, const std::string& path) {
  if (!e.message.starts_with(path)) e.message = oneLine(path + ": " + e.message);
  return e;
}

// A mesh source's chain: loaded and built, then written to `cache` (creating its folder) when that works.
Result<std::vector<GeometryImage>> buildMeshSource(const SceneSource& source, const std::string& cache,
                                                   const BuildOptions& options, Progress& progress, FILE* log) {
  auto mesh = loadMesh(source.path);
  if (!mesh) return naming(mesh.error(), source.path);
  auto levels = buildLevels(*mesh, options, progress);
  if (!levels) return naming(levels.error(), source.path);
  const std::string name = fs::path(source.path).filename().string();
  const fs::path folder = fs::path(cache).parent_path();
  std::error_code ec;
  fs::create_directories(folder, ec);
  const Status written = ec ? Status(makeError(ErrorCode::Io, folder.string() + ": cannot create: " + ec.message()))
                            : writeMcgimLevels(*levels, cache);
  logLine(log, written ? "scene: built " + name + " (cached as " + cache + ")"
                       : "scene: built " + name + " (not cached: " + written.error().message + ")");
  return levels;
}

// A mesh source's chain from its cache file when that reads, else built (buildMeshSource).
Result<std::vector<GeometryImage>> loadMeshSource(const Scene& scene, const SceneSource& source,
                                                  const BuildOptions& options, Progress& progress, FILE* log) {
  auto cache = meshCachePath(scene, source, options);
  if (!cache) return cache.error();
  std::error_code ec;
  if (fs::is_regular_file(*cache, ec)) {
    auto cached = readMcgimLevels(*cache);
    if (cached && !cached->empty()) {
      logLine(log, "scene: " + fs::path(source.path).filename().string() + " from the cache " + *cache);
      return cached;
    }
  }
  return buildMeshSource(source, *cache, options, progress, log);
}

}  // namespace

Result<Scene> gridScene(const SceneSource& source, const Box3& bounds, Vec3 up, int columns, int rows) {
  const std::string grid = "--grid " + std::to_string(columns) + "x" + std::to_string(rows);
  if (columns < 1 || rows < 1) return makeError(ErrorCode::BadUsage, grid + ": expected at least 1 column and 1 row");
  if (int64_t(columns) * rows > kMaxGridInstances)
    return makeError(ErrorCode::BadUsage, grid + ": more than " + std::to_string(kMaxGridInstances) + " instances");
  if (bounds.empty() || !std::isfinite(bounds.diagonal()))
    return makeError(ErrorCode::BadUsage, grid + ": the model's bounds are empty or not finite");
  const int axis = upAxis(up);
  if (axis < 0) return makeError(ErrorCode::BadUsage, grid + ": up is not an axis-aligned unit vector");
  const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
  const Vec3 extent = bounds.extent();
  double spacing = std::max(kGridSpacingFactor * std::max(extent[u], extent[v]), bounds.diagonal() * 1e-3);
  if (!(spacing > 0)) spacing = 1;
  Scene scene;
  scene.sources = {source};
  scene.instances.reserve(size_t(columns) * size_t(rows));
  const Vec3 centre = bounds.center();
  for (int row = 0; row < rows; ++row)
    for (int column = 0; column < columns; ++column) {
      Vec3 point;
      point[u] = (column - 0.5 * (columns - 1)) * spacing;
      point[v] = (row - 0.5 * (rows - 1)) * spacing;
      SceneInstance instance;
      instance.transform.translation = point - centre;
      scene.instances.push_back(instance);
    }
  return scene;
}

Result<std::pair<int, int>> parseGridSize(const std::string& text) {
  const Error bad = makeError(ErrorCode::BadUsage, "--grid " + text + ": expected COLUMNSxROWS, e.g. 10x10");
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return bad;
  const std::string_view all(text);
  const std::optional<int> columns = positiveInteger(all.substr(0, x)), rows = positiveInteger(all.substr(x + 1));
  if (!columns || !rows) return bad;
  return std::pair{*columns, *rows};
}

Box3 instanceBounds(const SceneInstance& instance, const Box3& source_bounds) {
  Box3 out;
  if (source_bounds.empty()) return out;
  const Box3& b = source_bounds;
  for (int k = 0; k < 8; ++k)
    out.add(instance.transform.apply({k & 1 ? b.hi.x : b.lo.x, k & 2 ? b.hi.y : b.lo.y, k & 4 ? b.hi.z : b.lo.z}));
  return out;
}

Box3 sceneBounds(const Scene& scene, const std::vector<Box3>& source_bounds) {
  assert(source_bounds.size() == scene.sources.size());
  Box3 out;
  for (const SceneInstance& instance : scene.instances) {
    if (instance.source >= source_bounds.size()) continue;
    const Box3 b = instanceBounds(instance, source_bounds[instance.source]);
    if (b.empty()) continue;
    out.add(b.lo);
    out.add(b.hi);
  }
  return out;
}

Result<std::string> meshCachePath(const Scene& scene, const SceneSource& source, const BuildOptions& options) {
  if (source.kind != SourceKind::Mesh) return makeError(ErrorCode::BadUsage, source.path + ": not a mesh source");
  auto bytes = detail::readFile(source.path);
  if (!bytes) return makeError(ErrorCode::Io, bytes.error().message);
  uint64_t h = fnv1a64(std::string_view(bytes->data(), bytes->size()), kLegacyFnvOffset);
  h = fnv1a64("\n", h);
  h = fnv1a64(describeAllOptions(options), h);
  const fs::path folder = fs::path(scene.path.empty() ? source.path : scene.path).parent_path();
  return (folder / ".mcgim-cache" / (fs::path(source.path).stem().string() + "-" + hex64(h) + ".exr")).string();
}

Result<std::vector<std::vector<GeometryImage>>> loadSceneSources(const Scene& scene, const BuildOptions& options,
                                                                 Progress& progress, FILE* log) {
  std::vector<std::vector<GeometryImage>> chains;
  chains.reserve(scene.sources.size());
  for (const SceneSource& source : scene.sources) {
    if (progress.cancelled()) return makeError(ErrorCode::Internal, "scene: cancelled");
    if (source.kind == SourceKind::Mcgim) {
      auto levels = readMcgimLevels(source.path);
      if (!levels) return naming(levels.error(), source.path);
      logLine(log, "scene: read " + fs::path(source.path).filename().string());
      chains.push_back(std::move(levels.value()));
      continue;
    }
    auto levels = loadMeshSource(scene, source, options, progress, log);
    if (!levels) return levels.error();
    chains.push_back(std::move(levels.value()));
  }
  return chains;
}

}  // namespace mcgim
