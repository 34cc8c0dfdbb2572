// Levels of detail (a chain of MCGIMs, mcgim_file.h): every level resident on the GPU and expanded once, so
// that drawing any level costs no expansion, and the choice of the level to draw from its error projected
// on the screen (GPU-free, testable). Every level is watertight by itself, so switching shows no crack.
#pragma once

#include <memory>
#include <vector>

#include "camera.h"
#include "expand.h"

namespace mcgim {

struct GpuMcgimChain {
  std::vector<std::unique_ptr<GpuMcgim>> levels;  // finest first
  // Per level, in world units: GeometryImage::error's max times the diagonal of level 0's bounding box (the
  // source's, to the builder's accuracy); +inf for a coarser level without an error, 0 for level 0 without one.
  std::vector<double> errors;
  Box3 bounds;  // level 0's defined samples
};
// The world-space errors of a chain's levels as GpuMcgimChain::errors defines them, from level 0's bounding-box
// diagonal and each level's GeometryImage::error (level 0 first).
std::vector<double> levelErrors(double diagonal, const std::vector<std::optional<SourceError>>& errors);
std::vector<double> levelErrors(const std::vector<GeometryImage>& levels);
// Uploads every level (uploadMcgim with `options`, flags computed per level). ErrorCode::BadInput for no level.
Result<std::unique_ptr<GpuMcgimChain>> uploadMcgimChain(Device& device, const ExpandPipeline& pipeline,
                                                        const std::vector<GeometryImage>& levels,
                                                        const UploadOptions& options = {});
// Expands every level in one submission.
Status expandChain(Device& device, const ExpandPipeline& pipeline, GpuMcgimChain& chain);

// Pixels a world-space length `error` covers at `distance` in a perspective view of vertical field of view
// fov_y (radians) and viewport_height pixels: error · viewport_height / (2 · tan(fov_y / 2) · distance);
// +inf at distance 0.
double projectedPixels(double error, double distance, double fov_y, int viewport_height);
// The distance from `eye` to the nearest point of the sphere around `bounds` (centre, half its diagonal); 0
// from inside it. The error projected there bounds the error anywhere on the object.
double distanceToBounds(const Vec3& eye, const Box3& bounds);
// The coarsest level whose error projects to at most pixel_error pixels at `distance` (level 0 when none
// does). Never finer at a larger distance, whatever the errors.
size_t chooseLevel(const std::vector<double>& errors, double distance, double fov_y, int viewport_height,
                   double pixel_error);

}  // namespace mcgim
