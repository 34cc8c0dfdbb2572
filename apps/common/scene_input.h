// A scene as the apps take it: a scene file (builder/scene.h), or one MCGIM or mesh laid out on a grid
// (--grid COLUMNSxROWS), loaded (meshes built and cached) and turned into the engine's instances.
#pragma once

#include <string>
#include <vector>

#include "camera.h"
#include "gpu_scene.h"
#include "scene.h"

namespace mcgim {

struct SceneInput {
  Scene scene;
  std::vector<std::vector<GeometryImage>> sources;  // per scene source, its level chain (finest first)
  std::vector<SceneInstanceDesc> instances;
};

// Whether `input` with `grid` names a scene: a .json file, or any input with a non-empty --grid.
bool isSceneInput(const std::string& input, const std::string& grid);

// The scene file `input`, or `input` (an MCGIM or a mesh, built with `options`) on a `grid` ("NxM") in the plane
// perpendicular to `up`. `log` gets loadSceneSources' lines. Errors name the file (scene files: the key) or the
// option.
Result<SceneInput> loadSceneInput(const std::string& input, const std::string& grid, UpAxis up,
                                  const BuildOptions& options, Progress& progress, FILE* log);

// The instance's transform for the engine.
gpu::GpuInstance gpuInstance(const SceneTransform& transform);

// The scene file's camera, else `options` framing the scene's world box.
Camera sceneCamera(const Scene& scene, const GpuScene& gpu, double aspect, const CameraOptions& options);

}  // namespace mcgim
