#include "renderer.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "gpu_texture.h"
#include "mesh_frag.spv.h"
#include "mesh_texture_frag.spv.h"
#include "mesh_texture_uv_vert.spv.h"
#include "mesh_texture_vert.spv.h"
#include "mesh_vert.spv.h"
#include "pipeline.h"

namespace mcgim {

Result<RenderMode> parseRenderMode(std::string_view name) {
  if (name == "shaded") return RenderMode::Shaded;
  if (name == "charts") return RenderMode::Charts;
  if (name == "normals") return RenderMode::Normals;
  if (name == "wireframe") return RenderMode::Wireframe;
  if (name == "seams") return RenderMode::Seams;
  if (name == "texture") return RenderMode::Texture;
  if (name == "texture-unlit") return RenderMode::TextureUnlit;
  if (name == "normal-map") return RenderMode::NormalMap;
  return makeError(ErrorCode::BadUsage,
                   "unknown render mode '" + std::string(name) +
                       "' (shaded, charts, normals, wireframe, seams, texture, texture-unlit, normal-map)");
}

Result<TextureFilter> parseTextureFilter(std::string_view name) {
  if (name == "anisotropic") return TextureFilter::Anisotropic;
  if (name == "trilinear") return TextureFilter::Trilinear;
  if (name == "nearest") return TextureFilter::Nearest;
  return makeError(ErrorCode::BadUsage,
                   "unknown texture filter '" + std::string(name) + "' (anisotropic, trilinear, nearest)");
}

const char* renderModeName(RenderMode mode) {
  switch (mode) {
    case RenderMode::Shaded:
      return "shaded";
    case RenderMode::Charts:
      return "charts";
    case RenderMode::Normals:
      return "normals";
    case RenderMode::Wireframe:
      return "wireframe";
    case RenderMode::Seams:
      return "seams";
    case RenderMode::Texture:
      return "texture";
    case RenderMode::TextureUnlit:
      return "texture-unlit";
    case RenderMode::NormalMap:
      return "normal-map";
  }
  return "?";
}

RenderPipelines::~RenderPipelines() {
  destroyPipelineObjects(device, {fill, lines, texture_grid, texture_mesh}, {layout, texture_layout},
                         {texture_set_layout});
}

namespace {

gpu::mat4 toGpu(const glm::mat4& m) {
  gpu::mat4 out;
  std::memcpy(out.m, &m[0][0], sizeof(out.m));
  return out;
}

// The push constants of every render pipeline: gpu::DrawParams, vertex and fragment stages.
constexpr VkPushConstantRange kDrawParamsRange{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                                               sizeof(gpu::DrawParams)};

}  // namespace

GraphicsPipelineDesc meshFillDesc() {
  GraphicsPipelineDesc desc;
  desc.bindings = {&kGpuVertexBinding, 1};
  desc.attributes = kGpuVertexAttributes;
  desc.cull_mode = VK_CULL_MODE_NONE;  // charts are lit two-sided; orientation shows in the normals mode
  desc.depth_bias = DepthBias::Dynamic;
  return desc;
}

GraphicsPipelineDesc meshLinesDesc() {
  GraphicsPipelineDesc desc = meshFillDesc();
  desc.polygon_mode = VK_POLYGON_MODE_LINE;
  desc.depth_bias = DepthBias::Off;
  desc.depth_write = false;
  return desc;
}

namespace {

// p->layout (push constants only), then p->fill and p->lines from mesh.vert + mesh.frag.
Status createMeshPipelines(Device& device, RenderPipelines* p, const PipelineTarget& target) {
  VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout_info.pushConstantRangeCount = 1;
  layout_info.pPushConstantRanges = &kDrawParamsRange;
  VK_CHECK(vkCreatePipelineLayout(device.device, &layout_info, nullptr, &p->layout));
  Result<VkShaderModule> vert = createShaderModule(device, kMeshVertSpv, sizeof(kMeshVertSpv));
  if (!vert) return vert.error();
  Result<VkShaderModule> frag = createShaderModule(device, kMeshFragSpv, sizeof(kMeshFragSpv));
  if (!frag) {
    vkDestroyShaderModule(device.device, *vert, nullptr);
    return frag.error();
  }
  VkResult r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, meshFillDesc(), &p->fill);
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, meshLinesDesc(), &p->lines);
  vkDestroyShaderModule(device.device, *vert, nullptr);
  vkDestroyShaderModule(device.device, *frag, nullptr);
  if (r != VK_SUCCESS) return vulkanError("vkCreateGraphicsPipelines(mesh.vert, mesh.frag)", r);
  return okStatus();
}

// Texture modes: p->texture_set_layout and p->texture_layout, then the fill state with a sampler set; the
// MCGIM variant (p->texture_grid) derives uv from gl_VertexIndex, the mesh variant (p->texture_mesh) reads
// them from binding 1.
Status createTexturePipelines(Device& device, RenderPipelines* p, const PipelineTarget& target) {
  VkDescriptorSetLayoutBinding sampler_binding{0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                               VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  set_info.bindingCount = 1;
  set_info.pBindings = &sampler_binding;
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set_info, nullptr, &p->texture_set_layout));
  if (Status st = createPipelineLayout(device, p->texture_set_layout, kDrawParamsRange, &p->texture_layout); !st)
    return st;
  Result<VkShaderModule> grid_vert = createShaderModule(device, kMeshTextureVertSpv, sizeof(kMeshTextureVertSpv));
  if (!grid_vert) return grid_vert.error();
  Result<VkShaderModule> uv_vert = createShaderModule(device, kMeshTextureUvVertSpv, sizeof(kMeshTextureUvVertSpv));
  Result<VkShaderModule> texture_frag = createShaderModule(device, kMeshTextureFragSpv, sizeof(kMeshTextureFragSpv));
  if (!uv_vert || !texture_frag) {
    vkDestroyShaderModule(device.device, *grid_vert, nullptr);
    if (uv_vert) vkDestroyShaderModule(device.device, *uv_vert, nullptr);
    if (texture_frag) vkDestroyShaderModule(device.device, *texture_frag, nullptr);
    return uv_vert ? texture_frag.error() : uv_vert.error();
  }
  GraphicsPipelineDesc grid = meshFillDesc();
  grid.attributes = grid.attributes.first(3);  // position, chart, normal
  VkResult r = createGraphicsPipeline(device.device, *grid_vert, *texture_frag, p->texture_layout, target, grid,
                                      &p->texture_grid);
  if (r == VK_SUCCESS) {
    const VkVertexInputBindingDescription mesh_bindings[2] = {kGpuVertexBinding,
                                                              {1, 2 * sizeof(float), VK_VERTEX_INPUT_RATE_VERTEX}};
    const VkVertexInputAttributeDescription mesh_attributes[3] = {
        kGpuVertexAttributes[0], kGpuVertexAttributes[2], {4, 1, VK_FORMAT_R32G32_SFLOAT, 0}};
    GraphicsPipelineDesc mesh = meshFillDesc();
    mesh.bindings = mesh_bindings;
    mesh.attributes = mesh_attributes;
    r = createGraphicsPipeline(device.device, *uv_vert, *texture_frag, p->texture_layout, target, mesh,
                               &p->texture_mesh);
  }
  vkDestroyShaderModule(device.device, *grid_vert, nullptr);
  vkDestroyShaderModule(device.device, *uv_vert, nullptr);
  vkDestroyShaderModule(device.device, *texture_frag, nullptr);
  if (r != VK_SUCCESS) return vulkanError("vkCreateGraphicsPipelines(mesh_texture*.vert, mesh_texture.frag)", r);
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<RenderPipelines>> createRenderPipelines(Device& device, VkFormat color, VkFormat depth,
                                                               VkRenderPass render_pass,
                                                               VkSampleCountFlagBits samples) {
  auto p = std::make_unique<RenderPipelines>();
  p->device = device.device;
  const PipelineTarget target{render_pass, color, depth, samples};
  if (Status st = createMeshPipelines(device, p.get(), target); !st) return st.error();
  if (Status st = createTexturePipelines(device, p.get(), target); !st) return st.error();
  return p;
}

namespace {

// The shader's mode constant of `mode` (mesh.frag, mesh_texture.frag).
uint32_t gpuMode(RenderMode mode) {
  switch (mode) {
    case RenderMode::Shaded:
      return gpu::kModeShaded;
    case RenderMode::Charts:
      return gpu::kModeCharts;
    case RenderMode::Normals:
      return gpu::kModeNormals;
    case RenderMode::Wireframe:
      return gpu::kModeWireframe;
    case RenderMode::Seams:
      return gpu::kModeSeams;
    case RenderMode::Texture:
      return gpu::kModeTexture;
    case RenderMode::TextureUnlit:
      return gpu::kModeTextureUnlit;
    case RenderMode::NormalMap:
      return gpu::kModeNormalMap;
  }
  return gpu::kModeShaded;
}

}  // namespace

gpu::DrawParams drawParams(const Camera& camera, uint32_t chart_count, RenderMode mode) {
  gpu::DrawParams params{};
  params.view_proj = toGpu(camera.view_proj);
  params.eye = {camera.eye.x, camera.eye.y, camera.eye.z, 1.0f};
  params.color = {0.95f, 0.15f, 0.1f, 1.0f};
  params.chart_count = chart_count;
  params.mode = gpuMode(mode);
  return params;
}

void recordDraw(VkCommandBuffer cmd, const RenderPipelines& pipelines, const DrawInput& input, RenderMode mode,
                const Camera& camera, uint32_t width, uint32_t height) {
  const bool textured = texturedMode(mode) && input.texture;
  if (texturedMode(mode) && !input.texture) mode = RenderMode::Shaded;
  gpu::DrawParams params = drawParams(camera, input.chart_count, mode);
  if (textured) {
    const VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    params.grid_width = std::max(1u, input.grid_width);
    params.max_anisotropy = std::max(1u, input.max_anisotropy);
    params.texture_map = {input.uv_scale[0], input.uv_scale[1], input.uv_offset[0], input.uv_offset[1]};
    const VkViewport viewport{0, 0, float(width), float(height), 0.0f, 1.0f};
    const VkRect2D scissor{{0, 0}, {width, height}};
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS,
                      input.uvs ? pipelines.texture_mesh : pipelines.texture_grid);
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    vkCmdSetDepthBias(cmd, 0.0f, 0.0f, 0.0f);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipelines.texture_layout, 0, 1, &input.texture, 0,
                            nullptr);
    VkBuffer buffers[2] = {input.vertices, input.uvs};
    VkDeviceSize offsets[2] = {0, 0};
    vkCmdBindVertexBuffers(cmd, 0, input.uvs ? 2 : 1, buffers, offsets);
    vkCmdBindIndexBuffer(cmd, input.indices, 0, VK_INDEX_TYPE_UINT32);
    vkCmdPushConstants(cmd, pipelines.texture_layout, stages, 0, sizeof(params), &params);
    if (input.indirect)
      vkCmdDrawIndexedIndirect(cmd, input.indirect, 0, 1, sizeof(VkDrawIndexedIndirectCommand));
    else
      vkCmdDrawIndexed(cmd, input.index_count, 1, 0, 0, 0);
    return;
  }
  recordMeshPasses(cmd, {pipelines.fill, pipelines.lines, pipelines.layout, VK_NULL_HANDLE}, params, mode, width,
                   height, [&](bool) { recordGeometryDraw(cmd, input); });
}

void recordGeometryDraw(VkCommandBuffer cmd, const DrawInput& input) {
  VkDeviceSize offset = 0;
  vkCmdBindVertexBuffers(cmd, 0, 1, &input.vertices, &offset);
  vkCmdBindIndexBuffer(cmd, input.indices, 0, VK_INDEX_TYPE_UINT32);
  if (input.indirect)
    vkCmdDrawIndexedIndirect(cmd, input.indirect, 0, 1, sizeof(VkDrawIndexedIndirectCommand));
  else
    vkCmdDrawIndexed(cmd, input.index_count, 1, 0, 0, 0);
}

void recordMeshPasses(VkCommandBuffer cmd, const MeshPasses& passes, gpu::DrawParams params, RenderMode mode,
                      uint32_t width, uint32_t height, const std::function<void(bool lines)>& draw) {
  const VkViewport viewport{0, 0, float(width), float(height), 0.0f, 1.0f};
  const VkRect2D scissor{{0, 0}, {width, height}};
  const VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  auto bind = [&](VkPipeline pipeline) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline);
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    if (passes.set)
      vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, passes.layout, 0, 1, &passes.set, 0, nullptr);
    vkCmdPushConstants(cmd, passes.layout, stages, 0, sizeof(params), &params);
  };
  bind(passes.fill);
  // The wireframe's fill is pushed back so its own edges pass the LESS_OR_EQUAL test of the line pass.
  if (mode == RenderMode::Wireframe)
    vkCmdSetDepthBias(cmd, 1.0f, 0.0f, 1.0f);
  else
    vkCmdSetDepthBias(cmd, 0.0f, 0.0f, 0.0f);
  draw(false);
  if (mode == RenderMode::Wireframe) {
    params.mode = gpu::kModeWireLines;
    params.color = {0.08f, 0.08f, 0.1f, 1.0f};
    bind(passes.lines);
    draw(true);
  }
}

Result<std::unique_ptr<RenderTarget>> createRenderTarget(Device& device, uint32_t width, uint32_t height,
                                                         uint32_t supersample) {
  if (supersample < 1 || supersample > uint32_t(kMaxSupersample))
    return makeError(ErrorCode::BadUsage, "supersample " + std::to_string(supersample) + " is outside [1, " +
                                              std::to_string(kMaxSupersample) + "]");
  const VkPhysicalDeviceLimits& limits = device.properties.limits;
  if (width < 1 || height < 1 || uint64_t(width) * supersample > limits.maxFramebufferWidth ||
      uint64_t(height) * supersample > limits.maxFramebufferHeight)
    return makeError(ErrorCode::BadUsage, "render target " + std::to_string(width) + "x" + std::to_string(height) +
                                              " at supersample " + std::to_string(supersample) + " exceeds " +
                                              std::to_string(limits.maxFramebufferWidth) + "x" +
                                              std::to_string(limits.maxFramebufferHeight));
  auto t = std::make_unique<RenderTarget>();
  t->supersample = supersample;
  width *= supersample;
  height *= supersample;
  t->width = width;
  t->height = height;
  auto color = createImage(device, width, height, kColorFormat,
                           VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  if (!color) return color.error();
  t->color = std::move(*color);
  auto depth = createImage(
      device, width, height, kDepthFormat,
      VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  if (!depth) return depth.error();
  t->depth = std::move(*depth);
  auto readback =
      createBuffer(device, VkDeviceSize(width) * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback);
  if (!readback) return readback.error();
  t->readback = std::move(*readback);
  return t;
}

void recordBeginColorDepthRendering(VkCommandBuffer cmd, const Image& color_image, const Image& depth_image,
                                    uint32_t width, uint32_t height, VkClearColorValue clear,
                                    VkAttachmentStoreOp depth_store) {
  transitionImage(cmd, color_image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, 0, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                  VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT);
  transitionImage(cmd, depth_image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL,
                  VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT,
                  VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT,
                  VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
  VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  color.imageView = color_image.view;
  color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  color.clearValue.color = clear;
  VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  depth.imageView = depth_image.view;
  depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth.storeOp = depth_store;
  depth.clearValue.depthStencil = {1.0f, 0};
  VkRenderingInfo info{VK_STRUCTURE_TYPE_RENDERING_INFO};
  info.renderArea = {{0, 0}, {width, height}};
  info.layerCount = 1;
  info.colorAttachmentCount = 1;
  info.pColorAttachments = &color;
  info.pDepthAttachment = &depth;
  vkCmdBeginRendering(cmd, &info);
}

void recordBeginRendering(VkCommandBuffer cmd, const RenderTarget& target) {
  // Depth is stored: the depth pyramid of scenes reads it (engine/cull.h).
  recordBeginColorDepthRendering(cmd, target.color, target.depth, target.width, target.height,
                                 {{0.16f, 0.17f, 0.20f, 1.0f}}, VK_ATTACHMENT_STORE_OP_STORE);
}

void recordEndRendering(VkCommandBuffer cmd, const RenderTarget& target) {
  vkCmdEndRendering(cmd);
  transitionImage(cmd, target.color, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                  VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
  recordCopyToReadback(cmd, target.color, {0, 0, 0}, {target.width, target.height, 1}, target.readback);
}

void recordCopyToReadback(VkCommandBuffer cmd, const Image& image, VkOffset3D offset, VkExtent3D extent,
                          const Buffer& readback) {
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageOffset = offset;
  region.imageExtent = extent;
  vkCmdCopyImageToBuffer(cmd, image.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &region);
  VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &barrier, 0, nullptr, 0,
                       nullptr);
}

Result<RenderedImage> readRenderTarget(Device& device, const RenderTarget& target) {
  if (!target.readback.coherent) {
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = target.readback.memory;
    range.size = VK_WHOLE_SIZE;
    VK_CHECK(vkInvalidateMappedMemoryRanges(device.device, 1, &range));
  }
  RenderedImage im;
  im.width = int(target.width);
  im.height = int(target.height);
  im.device = device.name();
  const auto* bytes = static_cast<const uint8_t*>(target.readback.mapped);
  im.rgba.assign(bytes, bytes + size_t(target.width) * target.height * 4);
  return downsampleImage(im, int(target.supersample));
}

Result<RenderedImage> renderToImage(Device& device, const RenderPipelines& pipelines, RenderTarget& target,
                                    const DrawInput& input, RenderMode mode, const Camera& camera) {
  Status st = submitAndWait(device, [&](VkCommandBuffer cmd) {
    recordBeginRendering(cmd, target);
    recordDraw(cmd, pipelines, input, mode, camera, target.width, target.height);
    recordEndRendering(cmd, target);
  });
  if (!st) return st.error();
  return readRenderTarget(device, target);
}

Result<std::unique_ptr<Engine>> createEngine(const DeviceOptions& options) {
  auto e = std::make_unique<Engine>();
  auto device = createDevice(options);
  if (!device) return device.error();
  e->device = std::move(*device);
  auto expand = createExpandPipeline(*e->device);
  if (!expand) return expand.error();
  e->expand = std::move(*expand);
  auto render = createRenderPipelines(*e->device);
  if (!render) return render.error();
  e->render = std::move(*render);
  return e;
}

namespace {

Status checkRenderSize(const RenderOptions& options) {
  if (options.width < 1 || options.height < 1 || options.supersample < 1)
    return makeError(ErrorCode::BadUsage, "render size " + std::to_string(options.width) + "x" +
                                              std::to_string(options.height) + " at supersample " +
                                              std::to_string(options.supersample) + " is empty");
  return okStatus();
}

Status checkDrawable(const GeometryImage& image) {
  if (expandIndexCount(image) == 0 || countDefined(image) < 3)
    return makeError(ErrorCode::BadInput, "MCGIM " + image.source + " has no triangles to render");
  return okStatus();
}

// Draws `mcgim` (the expanded `image`) framed by `bounds`.
Result<RenderedImage> drawExpanded(Engine& engine, RenderTarget& target, const GeometryImage& image,
                                   const GpuMcgim& mcgim, const Camera& camera, const RenderOptions& options) {
  if (texturedMode(options.mode)) {
    if (!options.texture || options.texture->empty())
      return makeError(ErrorCode::BadUsage, std::string("render mode ") + renderModeName(options.mode) +
                                                " needs a texture (mcgim texture; --texture TEX.png)");
    auto scale = textureScaleFor(image, options.texture->front(), "texture");
    if (!scale) return scale.error();
    auto texture =
        uploadTexture(*engine.device, *engine.render, *options.texture, TextureAddress::Clamp, options.texture_filter);
    if (!texture) return texture.error();
    return renderToImage(*engine.device, *engine.render, target, texturedDrawInput(mcgim, **texture, *scale),
                         options.mode, camera);
  }
  return renderToImage(*engine.device, *engine.render, target, drawInput(mcgim), options.mode, camera);
}

}  // namespace

Result<RenderedImage> renderMcgim(Engine& engine, const GeometryImage& image, const RenderOptions& options) {
  if (auto s = checkRenderSize(options); !s) return s.error();
  // The target first: it refuses sizes and supersampling the device cannot hold before any upload.
  auto target = createRenderTarget(*engine.device, uint32_t(options.width), uint32_t(options.height),
                                   uint32_t(options.supersample));
  if (!target) return target.error();
  if (auto s = checkDrawable(image); !s) return s.error();
  auto mcgim = uploadMcgim(*engine.device, *engine.expand, image);
  if (!mcgim) return mcgim.error();
  Status st = expand(*engine.device, *engine.expand, **mcgim);
  if (!st) return st.error();
  Camera camera = frameBox((*mcgim)->bounds, double(options.width) / double(options.height), options.camera);
  return drawExpanded(engine, **target, image, **mcgim, camera, options);
}

Result<RenderedImage> renderOffscreen(const GeometryImage& image, const RenderOptions& options) {
  DeviceOptions device_options;
  device_options.name = options.device;
  device_options.validation = options.validation;
  auto engine = createEngine(device_options);
  if (!engine) return engine.error();
  return renderMcgim(**engine, image, options);
}

Result<RenderedImage> renderMcgimLevels(Engine& engine, const std::vector<GeometryImage>& levels,
                                        const RenderOptions& options, size_t* drawn) {
  if (levels.empty()) return makeError(ErrorCode::BadInput, "an MCGIM chain needs at least one level");
  if (options.level != kAutoLevel && (options.level < 0 || size_t(options.level) >= levels.size()))
    return makeError(ErrorCode::BadUsage, "MCGIM " + levels[0].source + " has no level " +
                                              std::to_string(options.level) + " (it has " +
                                              std::to_string(levels.size()) + ")");
  if (options.level == kAutoLevel && !(options.pixel_error > 0))
    return makeError(ErrorCode::BadUsage, "the pixel error must be positive");
  if (auto s = checkRenderSize(options); !s) return s.error();
  auto target = createRenderTarget(*engine.device, uint32_t(options.width), uint32_t(options.height),
                                   uint32_t(options.supersample));
  if (!target) return target.error();
  for (const GeometryImage& level : levels)
    if (auto s = checkDrawable(level); !s) return s.error();
  auto chain = uploadMcgimChain(*engine.device, *engine.expand, levels);
  if (!chain) return chain.error();
  if (Status st = expandChain(*engine.device, *engine.expand, **chain); !st) return st.error();
  const Camera camera = frameBox((*chain)->bounds, double(options.width) / double(options.height), options.camera);
  size_t level = size_t(std::max(0, options.level));
  if (options.level == kAutoLevel) {
    const Vec3 eye{camera.eye.x, camera.eye.y, camera.eye.z};
    const double fov_y = std::clamp(options.camera.fov_deg, 1.0, 170.0) * 3.14159265358979323846 / 180.0;
    level = chooseLevel((*chain)->errors, distanceToBounds(eye, (*chain)->bounds), fov_y, options.height,
                        options.pixel_error);
  }
  RenderOptions drawn_options = options;
  if (texturedMode(options.mode) && options.level_textures) {
    if (level >= options.level_textures->size())
      return makeError(ErrorCode::BadUsage, "no texture for level " + std::to_string(level));
    drawn_options.texture = &(*options.level_textures)[level];
  } else if (level > 0 && texturedMode(options.mode)) {
    return makeError(ErrorCode::BadUsage,
                     "a texture follows level 0's grid; level " + std::to_string(level) + " cannot be drawn textured");
  }
  if (drawn) *drawn = level;
  return drawExpanded(engine, **target, levels[level], *(*chain)->levels[level], camera, drawn_options);
}

Result<RenderedImage> renderMesh(Engine& engine, const Mesh& mesh, const Box3& framed, const RenderOptions& options) {
  if (texturedMode(options.mode))
    return makeError(ErrorCode::BadUsage, std::string("a mesh is not drawn in mode ") + renderModeName(options.mode));
  if (auto s = checkRenderSize(options); !s) return s.error();
  auto target = createRenderTarget(*engine.device, uint32_t(options.width), uint32_t(options.height),
                                   uint32_t(options.supersample));
  if (!target) return target.error();
  Mesh drawn = mesh;  // uploadTexturedMesh's vertices, without a texture
  drawn.corner_uvs.assign(3 * mesh.faces.size(), Vec2{0, 0});
  auto gpu = uploadTexturedMesh(*engine.device, drawn);
  if (!gpu) return gpu.error();
  const Camera camera = frameBox(framed, double(options.width) / double(options.height), options.camera);
  return renderToImage(*engine.device, *engine.render, **target,
                       {(*gpu)->vertices.buffer, (*gpu)->indices.buffer, (*gpu)->index_count, 1, VK_NULL_HANDLE},
                       options.mode, camera);
}

Result<RenderedImage> renderOffscreenLevels(const std::vector<GeometryImage>& levels, const RenderOptions& options,
                                            size_t* drawn) {
  DeviceOptions device_options;
  device_options.name = options.device;
  device_options.validation = options.validation;
  auto engine = createEngine(device_options);
  if (!engine) return engine.error();
  return renderMcgimLevels(**engine, levels, options, drawn);
}

}  // namespace mcgim
