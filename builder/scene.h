// Scenes: many instances of MCGIMs or meshes, each with a transform, and an optional camera, read from a JSON
// scene file or laid out on a grid. GPU-free: the engine and the apps draw what this describes.
//
// A scene file:
//   {
//     "instances": [
//       {"mcgim": "horse.exr", "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": 1},
//       {"mesh": "meshes/bunny.obj", "translation": [0.3, 0, 0]}
//     ],
//     "camera": {"eye": [0, 0.1, 1], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 40}
//   }
// Top level: "instances" (required, a non-empty array) and "camera" (optional). Instance: exactly one of "mcgim"
// (an .exr or .mcz file) or "mesh" (a file loadMesh reads: .obj, .ply, .off, .gltf, .glb), relative to the
// scene file's folder or absolute, which must exist and must not be a scene (.json); "translation" (3 finite
// numbers, default 0), "rotation" (a quaternion x, y, z, w, normalized; its length within 1e-3 relative of 1;
// default identity), "scale" (uniform, finite, > 0, default 1). Camera: "eye" and "target" (required, 3 finite
// numbers each, distinct), "up" (default [0, 1, 0]; nonzero, not parallel to target − eye), "fov" (vertical,
// degrees in [1, 170], default 40). Any other key is an error.
#pragma once

#include <array>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "build.h"
#include "common.h"
#include "geometry_image.h"

namespace mcgim {

// Object space to world space: scale (uniform), then rotate, then translate.
struct SceneTransform {
  Vec3 translation{0, 0, 0};
  std::array<double, 4> rotation{0, 0, 0, 1};  // unit quaternion x, y, z, w
  double scale = 1;
  // The rotation alone.
  Vec3 rotate(Vec3 v) const;
  // rotate(scale * p) + translation.
  Vec3 apply(Vec3 p) const;
};

enum class SourceKind { Mcgim, Mesh };

// One file instances draw: an MCGIM (its level chain) or a mesh (built into one).
struct SceneSource {
  std::string path;  // resolved: relative to the scene file's folder, lexically normalized
  SourceKind kind = SourceKind::Mcgim;
};

struct SceneInstance {
  size_t source = 0;  // index into Scene::sources
  SceneTransform transform;
};

struct SceneCamera {
  Vec3 eye, target, up{0, 1, 0};
  double fov_deg = 40;  // vertical field of view
};

struct Scene {
  std::string path;                  // the scene file ("" for gridScene)
  std::vector<SceneSource> sources;  // distinct (path and kind), in order of first use
  std::vector<SceneInstance> instances;
  std::optional<SceneCamera> camera;
};

// True for the .json extension (case-insensitive).
bool isScenePath(const std::string& path);

// The scene in `json_text`; `path` is the scene file, for messages and to resolve relative paths. Every instance's
// file must exist. Errors: ErrorCode::BadInput, one line naming the file and the key path, e.g.
// "scene.json: instances[2].rotation: expected 4 numbers", "scene.json: not JSON: <the parser's message>".
// Never throws.
Result<Scene> parseScene(std::string_view json_text, const std::string& path);
// parseScene of the file at `path`. A file that cannot be opened is ErrorCode::BadInput "PATH: cannot open: ..."
// (as loadMesh's inputs).
Result<Scene> readScene(const std::string& path);

// columns × rows instances of `source` on a grid in the plane perpendicular to `up` (an axis-aligned unit vector,
// either sign), centred at the origin. Columns run along the first other axis (x, or y when up is ±x), rows along
// the second (z when up is ±y, else y or z). Spacing: 1.25 × the largest extent of `bounds` in that plane, at least
// bounds.diagonal() * 1e-3 (1 when that is 0 too). Instance k = row * columns + column; its translation puts the
// centre of `bounds` at its grid point (rotation identity, scale 1). Errors: ErrorCode::BadUsage for columns or
// rows < 1, more than 10,000 instances, empty or non-finite `bounds`, or an `up` that is not axis-aligned.
Result<Scene> gridScene(const SceneSource& source, const Box3& bounds, Vec3 up, int columns, int rows);
// "NxM" (N columns, M rows, each at least 1, e.g. "10x10") → {N, M}. Errors: ErrorCode::BadUsage
// "--grid TEXT: expected COLUMNSxROWS, e.g. 10x10".
Result<std::pair<int, int>> parseGridSize(const std::string& text);

// The world-space box of `instance`: the 8 corners of its source's `source_bounds` transformed (empty when
// `source_bounds` is).
Box3 instanceBounds(const SceneInstance& instance, const Box3& source_bounds);
// The union of instanceBounds over the scene's instances; source_bounds is indexed by source (one per source).
Box3 sceneBounds(const Scene& scene, const std::vector<Box3>& source_bounds);

// Where a mesh source's level chain is cached: <scene folder>/.mcgim-cache/<mesh stem>-<16 hex digits>.exr, the
// digits the FNV-1a 64-bit hash (from kLegacyFnvOffset) of the mesh file's bytes, a '\n', and
// describeAllOptions(options). For a scene without a file (gridScene) the folder is the mesh file's. Errors:
// ErrorCode::Io when the mesh file cannot be read; ErrorCode::BadUsage for a source that is not a mesh.
Result<std::string> meshCachePath(const Scene& scene, const SceneSource& source, const BuildOptions& options);

// Every source's level chain (finest first), in scene.sources order. An MCGIM is read (readMcgimLevels). A mesh is
// read from its cache file (meshCachePath) when that reads, else loaded (loadMesh), built (buildLevels with
// `options` and `progress`) and written to the cache (atomically, creating the cache folder); a cache that cannot
// be written is not an error (the log says so). `log` (may be null) gets one line per source: "scene: read
// horse.exr", "scene: built bunny.obj (cached as PATH)", "scene: built bunny.obj (not cached: WHY)" or
// "scene: bunny.obj from the cache PATH". Errors name the source file; ErrorCode::Internal "scene: cancelled"
// when `progress` is cancelled between sources.
Result<std::vector<std::vector<GeometryImage>>> loadSceneSources(const Scene& scene, const BuildOptions& options,
                                                                 Progress& progress = nullProgress(),
                                                                 FILE* log = nullptr);

}  // namespace mcgim
