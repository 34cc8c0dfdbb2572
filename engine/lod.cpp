// Levels of detail: resident chains and the projected-error choice.
#include "lod.h"

#include <cmath>
#include <limits>

namespace mcgim {

std::vector<double> levelErrors(const std::vector<GeometryImage>& levels) {
  Box3 bounds;
  if (!levels.empty())
    for (size_t i = 0; i < levels[0].size(); ++i)
      if (levels[0].defined(i)) {
        const Float3& p = levels[0].position[i];
        bounds.add(Vec3{p[0], p[1], p[2]});
      }
  const double diagonal = bounds.empty() ? 0.0 : bounds.diagonal();
  std::vector<double> errors;
  for (size_t k = 0; k < levels.size(); ++k) {
    if (levels[k].error)
      errors.push_back(levels[k].error->max * diagonal);
    else
      errors.push_back(k == 0 ? 0.0 : std::numeric_limits<double>::infinity());
  }
  return errors;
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
  chain->errors = levelErrors(levels);
  chain->bounds = chain->levels.front()->bounds;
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
