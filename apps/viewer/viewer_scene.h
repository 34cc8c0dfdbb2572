// The viewer's scene mode (`mcgim view SCENE.json`, `mcgim view IN --grid NxM`): the scene's instances culled on
// the GPU and drawn with indirect draws inside the viewer's render pass, the overlay's Scene section (tiles and
// triangles drawn and culled, the culling switches, the level of detail).
#pragma once

#include <memory>
#include <optional>

#include "gpu_scene.h"
#include "scene_input.h"

namespace mcgim::viewer {

class SceneView {
 public:
  // Uploads `input` and makes the pipelines for subpass 0 of `render_pass` (colour `format`) with `samples`.
  static Result<std::unique_ptr<SceneView>> create(Device& device, const ExpandPipeline& expand,
                                                   VkRenderPass render_pass, VkFormat format,
                                                   VkSampleCountFlagBits samples, SceneInput input);
  const Box3& bounds() const { return scene_->bounds; }
  const SceneInput& input() const { return input_; }

  // Before the render pass into `depth` (every earlier frame must have completed): the previous frame's figures,
  // this frame's plan, the cull passes. After it: the copy of the totals and, with occlusion, the depth pyramid
  // the next frame tests against.
  Status prepare(VkCommandBuffer cmd, const Camera& camera, int viewport_height, double fov_y, const Image& depth);
  void draw(VkCommandBuffer cmd, RenderMode mode, const Camera& camera, uint32_t width, uint32_t height) const;
  void finish(VkCommandBuffer cmd, const Camera& camera, const Image& depth);

  // The overlay's Scene section.
  void drawUi();

  bool cull = true, frustum = true, cone = true, faces = true, occlusion = false;
  int level = kAutoLevel;  // every instance at this level, or each its own (kAutoLevel)
  const SceneStats& stats() const { return stats_; }

 private:
  Device* device_ = nullptr;
  SceneInput input_;
  std::unique_ptr<CullPipeline> cull_;
  std::unique_ptr<ScenePipelines> pipelines_;
  std::unique_ptr<GpuScene> scene_;
  ScenePlan plan_;
  bool planned_ = false;
  std::optional<glm::mat4> pyramid_view_;  // the camera of the frame whose depth the pyramid holds
  SceneStats stats_;
  size_t max_levels_ = 1;
};

}  // namespace mcgim::viewer
