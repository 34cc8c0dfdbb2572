// The viewer's own GPU passes beside the engine's draw: a chart-id attachment (R32_UINT, dynamic rendering)
// read back under the cursor to pick a chart, the selected chart's highlight blended inside the viewer's
// render pass, and the 2D geometry-image picture: ImGui 1.86's Vulkan backend binds only its font texture
// (ImDrawCmd::TextureId is ignored, and its set layout has an immutable font sampler, so no compatible set can
// be bound), so the picture is a textured quad of the viewer's own pipeline drawn from an ImGui draw callback.
#pragma once

#include <memory>

#include "renderer.h"

namespace mcgim::viewer {

struct ViewerPipelines {
  VkDevice device = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pick = VK_NULL_HANDLE;       // dynamic rendering: R32_UINT colour + kDepthFormat
  VkPipeline highlight = VK_NULL_HANDLE;  // subpass 0 of the viewer's render pass, blended, no depth write
  VkDescriptorSetLayout picture_set_layout = VK_NULL_HANDLE;  // binding 0: combined image sampler
  VkPipelineLayout picture_layout = VK_NULL_HANDLE;
  VkPipeline picture = VK_NULL_HANDLE;  // subpass 0, no depth test, scissored by the caller

  ViewerPipelines() = default;
  ViewerPipelines(const ViewerPipelines&) = delete;
  ViewerPipelines& operator=(const ViewerPipelines&) = delete;
  ~ViewerPipelines();
};
// `samples`: the render pass's (highlight and picture draw in it; the pick target is single-sampled).
Result<std::unique_ptr<ViewerPipelines>> createViewerPipelines(Device& device, VkRenderPass render_pass,
                                                               VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT);

// Draws chart `selected` of `input` in `rgba` (blended over what the engine drew, same depth).
void recordHighlight(VkCommandBuffer cmd, const ViewerPipelines& pipelines, const DrawInput& input,
                     const Camera& camera, uint32_t selected, const float rgba[4], uint32_t width, uint32_t height);

struct PickTarget {
  uint32_t width = 0, height = 0;
  Image ids, depth;
  Buffer readback;  // one uint32
};
Result<std::unique_ptr<PickTarget>> createPickTarget(Device& device, uint32_t width, uint32_t height);
// Renders the chart ids of `input` seen through `camera` and returns the one at pixel (x, y) (row 0 at the
// top), gpu::kGpuUndefinedChart for the background or outside the target. Waits for the queue.
Result<uint32_t> pickChart(Device& device, const ViewerPipelines& pipelines, PickTarget& target, const DrawInput& input,
                           const Camera& camera, int x, int y);

// An RGBA8 picture sampled (nearest) by the picture pipeline.
struct PictureTexture {
  VkDevice device = VK_NULL_HANDLE;
  Image image;
  VkSampler sampler = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;

  PictureTexture() = default;
  PictureTexture(const PictureTexture&) = delete;
  PictureTexture& operator=(const PictureTexture&) = delete;
  ~PictureTexture();
};
// Creates the texture, or refills it when the size is unchanged (the caller waits for the GPU to be idle).
Status updatePicture(Device& device, const ViewerPipelines& pipelines, PictureTexture& texture,
                     const std::vector<uint8_t>& rgba, uint32_t width, uint32_t height);

// Draws `texture` over the framebuffer rectangle [x0, x1) × [y0, y1) (pixels, may extend past the scissor),
// clipped to `scissor`, inside the viewer's render pass of a width×height framebuffer.
void recordPicture(VkCommandBuffer cmd, const ViewerPipelines& pipelines, const PictureTexture& texture, float x0,
                   float y0, float x1, float y1, VkRect2D scissor, uint32_t width, uint32_t height);

}  // namespace mcgim::viewer
