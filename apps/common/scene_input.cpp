#include "scene_input.h"

#include "mcgim_file.h"

namespace mcgim {

bool isSceneInput(const std::string& input, const std::string& grid) { return isScenePath(input) || !grid.empty(); }

gpu::GpuInstance gpuInstance(const SceneTransform& t) {
  return {{float(t.rotation[0]), float(t.rotation[1]), float(t.rotation[2]), float(t.rotation[3])},
          {float(t.translation.x), float(t.translation.y), float(t.translation.z), float(t.scale)}};
}

namespace {

// `input` (not a scene file) loaded or built, as the one source of a grid scene.
Result<SceneInput> gridInput(const std::string& input, const std::string& grid, UpAxis up, const BuildOptions& options,
                             Progress& progress) {
  auto size = parseGridSize(grid);
  if (!size) return size.error();
  SceneInput in;
  const SceneSource source{input, isMcgimPath(input) ? SourceKind::Mcgim : SourceKind::Mesh};
  if (source.kind == SourceKind::Mcgim) {
    auto levels = readMcgimLevels(input);
    if (!levels) return levels.error();
    in.sources.push_back(std::move(*levels));
  } else {
    auto mesh = loadMesh(input);
    if (!mesh) return mesh.error();
    auto levels = buildLevels(*mesh, options, progress);
    if (!levels) return levels.error();
    in.sources.push_back(std::move(*levels));
  }
  auto scene = gridScene(source, definedBounds(in.sources[0][0]), upVector(up), size->first, size->second);
  if (!scene) return scene.error();
  in.scene = std::move(*scene);
  return in;
}

}  // namespace

Result<SceneInput> loadSceneInput(const std::string& input, const std::string& grid, UpAxis up,
                                  const BuildOptions& options, Progress& progress, FILE* log) {
  SceneInput in;
  if (isScenePath(input)) {
    if (!grid.empty())
      return makeError(ErrorCode::BadUsage, input + ": --grid lays out one MCGIM or mesh, not a scene");
    auto scene = readScene(input);
    if (!scene) return scene.error();
    in.scene = std::move(*scene);
    auto sources = loadSceneSources(in.scene, options, progress, log);
    if (!sources) return sources.error();
    in.sources = std::move(*sources);
  } else {
    auto grid_in = gridInput(input, grid, up, options, progress);
    if (!grid_in) return grid_in.error();
    in = std::move(*grid_in);
  }
  for (const SceneInstance& instance : in.scene.instances)
    in.instances.push_back({uint32_t(instance.source), gpuInstance(instance.transform)});
  return in;
}

Camera sceneCamera(const Scene& scene, const GpuScene& gpu, double aspect, const CameraOptions& options) {
  if (!scene.camera) return frameBox(gpu.bounds, aspect, options);
  const SceneCamera& c = *scene.camera;
  return lookAtCamera(c.eye, c.target, c.up, c.fov_deg, aspect, gpu.bounds, nearestInstanceDistance(gpu, c.eye));
}

}  // namespace mcgim
