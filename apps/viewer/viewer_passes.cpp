#include "viewer_passes.h"

#include <cstring>
#include <span>

#include "pipeline.h"
#include "viewer_highlight_frag.spv.h"
#include "viewer_pick_frag.spv.h"
#include "viewer_pick_vert.spv.h"
#include "viewer_picture_frag.spv.h"
#include "viewer_picture_vert.spv.h"
#include "viewer_shared.h"

namespace mcgim::viewer {

namespace {

constexpr VkFormat kPickFormat = VK_FORMAT_R32_UINT;

gpu::ViewerParams viewerParams(const Camera& camera, uint32_t selected, const float rgba[4]) {
  gpu::ViewerParams p{};
  std::memcpy(p.view_proj.m, &camera.view_proj[0][0], sizeof(p.view_proj.m));
  p.color = {rgba[0], rgba[1], rgba[2], rgba[3]};
  p.selected = selected;
  return p;
}

void setViewport(VkCommandBuffer cmd, uint32_t width, uint32_t height) {
  VkViewport viewport{0, 0, float(width), float(height), 0.0f, 1.0f};
  VkRect2D scissor{{0, 0}, {width, height}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
}

}  // namespace

ViewerPipelines::~ViewerPipelines() {
  destroyPipelineObjects(device, {pick, highlight, picture}, {picture_layout, layout}, {picture_set_layout});
}

namespace {

// p->layout (push constants gpu::ViewerParams), p->picture_set_layout and p->picture_layout (the picture's
// sampler set, push constants gpu::PictureParams).
Status createViewerLayouts(Device& device, ViewerPipelines* p) {
  VkPushConstantRange push{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(gpu::ViewerParams)};
  VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout_info.pushConstantRangeCount = 1;
  layout_info.pPushConstantRanges = &push;
  VK_CHECK(vkCreatePipelineLayout(device.device, &layout_info, nullptr, &p->layout));

  VkDescriptorSetLayoutBinding picture_binding{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                               VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  set_info.bindingCount = 1;
  set_info.pBindings = &picture_binding;
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set_info, nullptr, &p->picture_set_layout));
  VkPushConstantRange picture_push{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(gpu::PictureParams)};
  VkPipelineLayoutCreateInfo picture_layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  picture_layout_info.setLayoutCount = 1;
  picture_layout_info.pSetLayouts = &p->picture_set_layout;
  picture_layout_info.pushConstantRangeCount = 1;
  picture_layout_info.pPushConstantRanges = &picture_push;
  VK_CHECK(vkCreatePipelineLayout(device.device, &picture_layout_info, nullptr, &p->picture_layout));
  return okStatus();
}

// The viewer's shader modules, in the order of ViewerShader; on failure none is left.
enum ViewerShader { kPickVert, kPickFrag, kHighlightFrag, kPictureVert, kPictureFrag, kViewerShaderCount };
Status createViewerShaders(Device& device, VkShaderModule (&modules)[kViewerShaderCount]) {
  const std::pair<const uint32_t*, size_t> code[kViewerShaderCount] = {
      {kViewerPickVertSpv, sizeof(kViewerPickVertSpv)},
      {kViewerPickFragSpv, sizeof(kViewerPickFragSpv)},
      {kViewerHighlightFragSpv, sizeof(kViewerHighlightFragSpv)},
      {kViewerPictureVertSpv, sizeof(kViewerPictureVertSpv)},
      {kViewerPictureFragSpv, sizeof(kViewerPictureFragSpv)}};
  for (int i = 0; i < kViewerShaderCount; ++i) {
    auto m = createShaderModule(device, code[i].first, code[i].second);
    if (!m) {
      for (VkShaderModule done : modules)
        if (done) vkDestroyShaderModule(device.device, done, nullptr);
      return m.error();
    }
    modules[i] = *m;
  }
  return okStatus();
}

// The pick state: triangles of the position and chart of gpu::GpuVertex, depth test + write, writing R only.
GraphicsPipelineDesc pickDesc() {
  GraphicsPipelineDesc desc;
  desc.bindings = {&kGpuVertexBinding, 1};
  desc.attributes = std::span(kGpuVertexAttributes).first(2);
  desc.blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT;
  return desc;
}

// The highlight: the pick state blended over the colour, without depth write, pulled towards the eye.
GraphicsPipelineDesc highlightDesc() {
  GraphicsPipelineDesc desc = pickDesc();
  desc.depth_write = false;
  // Pulled towards the eye: the engine's fill of the same triangles comes from another pipeline, whose
  // depths need not match these bit for bit.
  desc.depth_bias = DepthBias::Static;
  desc.depth_bias_constant = -4.0f;
  desc.depth_bias_slope = -2.0f;
  desc.blend = kAlphaBlend;
  return desc;
}

// The picture: a triangle strip without vertex input, depth test or blending.
GraphicsPipelineDesc pictureDesc() {
  GraphicsPipelineDesc desc = highlightDesc();
  desc.bindings = {};
  desc.attributes = {};
  desc.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_STRIP;
  desc.depth_bias = DepthBias::Off;
  desc.depth_bias_constant = desc.depth_bias_slope = 0.0f;
  desc.depth_test = false;
  desc.blend.blendEnable = VK_FALSE;  // the other blend fields stay the highlight's (unused)
  return desc;
}

}  // namespace

Result<std::unique_ptr<ViewerPipelines>> createViewerPipelines(Device& device, VkRenderPass render_pass,
                                                               VkSampleCountFlagBits samples) {
  auto p = std::make_unique<ViewerPipelines>();
  p->device = device.device;
  if (Status st = createViewerLayouts(device, p.get()); !st) return st.error();
  VkShaderModule modules[kViewerShaderCount] = {};
  if (Status st = createViewerShaders(device, modules); !st) return st.error();
  // The pick target is single-sampled (dynamic rendering); highlight and picture draw in the render pass.
  const PipelineTarget pick_target{.color = kPickFormat, .depth = kDepthFormat};
  const PipelineTarget pass_target{.render_pass = render_pass, .samples = samples};
  VkResult r = createGraphicsPipeline(device.device, modules[kPickVert], modules[kPickFrag], p->layout, pick_target,
                                      pickDesc(), &p->pick);
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, modules[kPickVert], modules[kHighlightFrag], p->layout, pass_target,
                               highlightDesc(), &p->highlight);
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, modules[kPictureVert], modules[kPictureFrag], p->picture_layout,
                               pass_target, pictureDesc(), &p->picture);
  for (VkShaderModule m : modules) vkDestroyShaderModule(device.device, m, nullptr);
  if (r != VK_SUCCESS) return vulkanError("vkCreateGraphicsPipelines(viewer_pick, viewer_highlight)", r);
  return p;
}

void recordHighlight(VkCommandBuffer cmd, const ViewerPipelines& pipelines, const DrawInput& input,
                     const Camera& camera, uint32_t selected, const float rgba[4], uint32_t width, uint32_t height) {
  gpu::ViewerParams params = viewerParams(camera, selected, rgba);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.highlight);
  setViewport(cmd, width, height);
  vkCmdPushConstants(cmd, pipelines.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                     sizeof(params), &params);
  recordGeometryDraw(cmd, input);
}

Result<std::unique_ptr<PickTarget>> createPickTarget(Device& device, uint32_t width, uint32_t height) {
  auto t = std::make_unique<PickTarget>();
  t->width = width;
  t->height = height;
  auto ids = createImage(device, width, height, kPickFormat,
                         VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  if (!ids) return ids.error();
  t->ids = std::move(*ids);
  auto depth = createImage(device, width, height, kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT);
  if (!depth) return depth.error();
  t->depth = std::move(*depth);
  auto readback = createBuffer(device, sizeof(uint32_t), VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback);
  if (!readback) return readback.error();
  t->readback = std::move(*readback);
  return t;
}

Result<uint32_t> pickChart(Device& device, const ViewerPipelines& pipelines, PickTarget& target, const DrawInput& input,
                           const Camera& camera, int x, int y) {
  if (x < 0 || y < 0 || uint32_t(x) >= target.width || uint32_t(y) >= target.height) return gpu::kGpuUndefinedChart;
  const float none[4] = {0, 0, 0, 0};
  gpu::ViewerParams params = viewerParams(camera, gpu::kGpuUndefinedChart, none);
  Status st = submitAndWait(device, [&](VkCommandBuffer cmd) {
    VkClearColorValue none_chart{};
    none_chart.uint32[0] = gpu::kGpuUndefinedChart;
    recordBeginColorDepthRendering(cmd, target.ids, target.depth, target.width, target.height, none_chart,
                                   VK_ATTACHMENT_STORE_OP_DONT_CARE);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.pick);
    setViewport(cmd, target.width, target.height);
    vkCmdPushConstants(cmd, pipelines.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                       sizeof(params), &params);
    recordGeometryDraw(cmd, input);
    vkCmdEndRendering(cmd);
    transitionImage(cmd, target.ids, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                    VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
                    VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    recordCopyToReadback(cmd, target.ids, {x, y, 0}, {1, 1, 1}, target.readback);
  });
  if (!st) return st.error();
  if (!target.readback.coherent) {
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = target.readback.memory;
    range.size = VK_WHOLE_SIZE;
    VK_CHECK(vkInvalidateMappedMemoryRanges(device.device, 1, &range));
  }
  uint32_t chart = 0;
  std::memcpy(&chart, target.readback.mapped, sizeof(chart));
  return chart;
}

PictureTexture::~PictureTexture() {
  if (!device) return;
  if (pool) vkDestroyDescriptorPool(device, pool, nullptr);
  if (sampler) vkDestroySampler(device, sampler, nullptr);
}

Status updatePicture(Device& device, const ViewerPipelines& pipelines, PictureTexture& t,
                     const std::vector<uint8_t>& rgba, uint32_t width, uint32_t height) {
  if (width == 0 || height == 0 || rgba.size() != size_t(width) * height * 4)
    return makeError(ErrorCode::Internal, "updatePicture: pixel count does not match the size");
  t.device = device.device;
  if (!t.sampler) {
    VkSamplerCreateInfo info{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = info.minFilter = VK_FILTER_NEAREST;
    info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    info.maxLod = 0.0f;
    VK_CHECK(vkCreateSampler(device.device, &info, nullptr, &t.sampler));
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1};
    VkDescriptorPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pool_info.maxSets = 1;
    pool_info.poolSizeCount = 1;
    pool_info.pPoolSizes = &size;
    VK_CHECK(vkCreateDescriptorPool(device.device, &pool_info, nullptr, &t.pool));
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = t.pool;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &pipelines.picture_set_layout;
    VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &t.set));
  }
  if (t.image.width != width || t.image.height != height) {
    auto image = createImage(device, width, height, VK_FORMAT_R8G8B8A8_UNORM,
                             VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    if (!image) return image.error();
    t.image = std::move(*image);
    VkDescriptorImageInfo image_info{t.sampler, t.image.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    write.dstSet = t.set;
    write.descriptorCount = 1;
    write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    write.pImageInfo = &image_info;
    vkUpdateDescriptorSets(device.device, 1, &write, 0, nullptr);
  }
  return uploadImage(device, t.image, rgba.data(), rgba.size(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
}

void recordPicture(VkCommandBuffer cmd, const ViewerPipelines& pipelines, const PictureTexture& texture, float x0,
                   float y0, float x1, float y1, VkRect2D scissor, uint32_t width, uint32_t height) {
  if (!texture.set || width == 0 || height == 0 || scissor.extent.width == 0 || scissor.extent.height == 0) return;
  gpu::PictureParams params{};
  params.rect = {2.0f * x0 / float(width) - 1.0f, 2.0f * y0 / float(height) - 1.0f, 2.0f * x1 / float(width) - 1.0f,
                 2.0f * y1 / float(height) - 1.0f};
  params.uv = {0.0f, 0.0f, 1.0f, 1.0f};
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.picture);
  VkViewport viewport{0, 0, float(width), float(height), 0.0f, 1.0f};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.picture_layout, 0, 1, &texture.set, 0,
                          nullptr);
  vkCmdPushConstants(cmd, pipelines.picture_layout, VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(params), &params);
  vkCmdDraw(cmd, 4, 1, 0, 0);
}

}  // namespace mcgim::viewer
