// Levels of detail: resident chains and the projected-error choice.
#include "lod.h"

#include <cmath>
#include <limits>

namespace mcgim {

std::vector<double> levelErrors(double diagonal, const std::vector<std::optional<SourceError>>& errors) {
  std::vector<double> world;
  for (size_t k = 0; k < errors.size(); ++k) {
    if (errors[k])
      world.push_back(errors[k]->max * diagonal);
    else
      world.push_back(k == 0 ? 0.0 : std::numeric_limits<double>::infinity());
  }
  return world;
}

std::vector<double> levelErrors(const std::vector<GeometryImage>& levels) {
  if (levels.empty()) return {};
  const Box3 bounds = definedBounds(levels[0]);
  std::vector<std::optional<SourceError>> errors;
  for (const GeometryImage& level : levels) errors.push_back(level.error);
  return levelErrors(bounds.empty() ? 0.0 : bounds.diagonal(), errors);
}

Result<std::unique_ptr<GpuMcgimChain>> uploadMcgimChain(Device& device, const ExpandPipeline& pipeline,
                                                        const std::vector<GeometryImage>& levels,
                                                        const UploadOptions& options) {
  if (levels.empty()) return makeError(ErrorCode::BadInput, "an MCGIM chain needs at least one level");
  auto chain = std::make_unique<GpuMcgimChain>();
  for (const GeometryImage& level : levels) {
    auto gpu = uploadMcgim(device, pipeline, level, options);
    if (!gpu) return gpu.error();
    chain->levels.push_back(std::move(*gpu));
  }
  chain->bounds = chain->levels.front()->bounds;
  std::vector<std::optional<SourceError>> errors;
  for (const GeometryImage& level : levels) errors.push_back(level.error);
  chain->errors = levelErrors(chain->bounds.empty() ? 0.0 : chain->bounds.diagonal(), errors);
  return chain;
}

Status expandChain(Device& device, const ExpandPipeline& pipeline, GpuMcgimChain& chain) {
  return submitAndWait(device, [&](VkCommandBuffer cmd) {
    for (const auto& level : chain.levels) recordExpand(cmd, pipeline, *level);
  });
}

double projectedPixels(double error, double distance, double fov_y, int viewport_height) {
  if (!(distance > 0)) return std::numeric_limits<double>::infinity();
  return error * double(viewport_height) / (2.0 * std::tan(0.5 * fov_y) * distance);
}

double distanceToBounds(const Vec3& eye, const Box3& bounds) {
  if (bounds.empty()) return 0;
  return std::max(0.0, length(eye - bounds.center()) - 0.5 * bounds.diagonal());
}

size_t chooseLevel(const std::vector<double>& errors, double distance, double fov_y, int viewport_height,
                   double pixel_error) {
  // Each level's test is monotone in the distance, so the largest level passing it is too.
  for (size_t k = errors.size(); k-- > 1;)
    if (projectedPixels(errors[k], distance, fov_y, viewport_height) <= pixel_error) return k;
  return 0;
}

}  // namespace mcgim
