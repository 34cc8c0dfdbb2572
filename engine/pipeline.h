// Graphics pipelines: one create function for every graphics pipeline of the engine and the viewer, over a
// small description of the state that differs between them, and the vertex layout of gpu::GpuVertex.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <vector>

#include "device.h"
#include "shared.h"

namespace mcgim {

// gpu::GpuVertex as vertex input: binding 0; locations 0..3 = position, chart, normal, flags.
inline constexpr VkVertexInputBindingDescription kGpuVertexBinding{0, sizeof(gpu::GpuVertex),
                                                                   VK_VERTEX_INPUT_RATE_VERTEX};
inline constexpr VkVertexInputAttributeDescription kGpuVertexAttributes[4] = {
    {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(gpu::GpuVertex, position)},
    {1, 0, VK_FORMAT_R32_UINT, offsetof(gpu::GpuVertex, chart)},
    {2, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(gpu::GpuVertex, normal)},
    {3, 0, VK_FORMAT_R32_UINT, offsetof(gpu::GpuVertex, flags)}};

// Colour blending of the one colour attachment: none, writing RGBA.
inline constexpr VkPipelineColorBlendAttachmentState kOpaqueBlend{
    VK_FALSE,
    VK_BLEND_FACTOR_ZERO,
    VK_BLEND_FACTOR_ZERO,
    VK_BLEND_OP_ADD,
    VK_BLEND_FACTOR_ZERO,
    VK_BLEND_FACTOR_ZERO,
    VK_BLEND_OP_ADD,
    VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT};
// "Over" with straight alpha: rgb = src.a · src + (1 − src.a) · dst, a = src.a.
inline constexpr VkPipelineColorBlendAttachmentState kAlphaBlend{
    VK_TRUE,
    VK_BLEND_FACTOR_SRC_ALPHA,
    VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA,
    VK_BLEND_OP_ADD,
    VK_BLEND_FACTOR_ONE,
    VK_BLEND_FACTOR_ZERO,
    VK_BLEND_OP_ADD,
    VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT};

enum class DepthBias {
  Off,
  Static,   // GraphicsPipelineDesc::depth_bias_constant / depth_bias_slope
  Dynamic,  // vkCmdSetDepthBias before each draw (VK_DYNAMIC_STATE_DEPTH_BIAS)
};

// What differs between pipelines. Every pipeline also has: one viewport and one scissor, both dynamic;
// counter-clockwise front faces; line width 1; depth compare LESS_OR_EQUAL; one colour attachment.
struct GraphicsPipelineDesc {
  std::span<const VkVertexInputBindingDescription> bindings;  // empty (with `attributes`): no vertex input
  std::span<const VkVertexInputAttributeDescription> attributes;
  VkPrimitiveTopology topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPolygonMode polygon_mode = VK_POLYGON_MODE_FILL;
  VkCullModeFlags cull_mode = VK_CULL_MODE_NONE;
  DepthBias depth_bias = DepthBias::Off;
  float depth_bias_constant = 0.0f, depth_bias_slope = 0.0f;  // the rasterization state's factors
  bool depth_test = true, depth_write = true;
  VkPipelineColorBlendAttachmentState blend = kOpaqueBlend;
};

// Where a pipeline draws: subpass 0 of `render_pass` when it is given, else dynamic rendering with one colour
// attachment of format `color` and a depth attachment of format `depth`; `samples` a pixel either way.
struct PipelineTarget {
  VkRenderPass render_pass = VK_NULL_HANDLE;
  VkFormat color = VK_FORMAT_UNDEFINED;
  VkFormat depth = VK_FORMAT_UNDEFINED;
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
};

// A shader module of `bytes` bytes of SPIR-V. ErrorCode::Vulkan when the driver refuses it.
Result<VkShaderModule> createShaderModule(Device& device, const uint32_t* code, size_t bytes);

// Writes the pipeline of `vert` + `frag` (entry points "main") with `layout` to `*pipeline` and returns
// vkCreateGraphicsPipelines' result; the caller owns the modules and names the pipeline in its errors.
VkResult createGraphicsPipeline(VkDevice device, VkShaderModule vert, VkShaderModule frag, VkPipelineLayout layout,
                                const PipelineTarget& target, const GraphicsPipelineDesc& desc, VkPipeline* pipeline);

// Compute pipelines: `code` (SPIR-V, `bytes` bytes, entry point "main") with `layout`; `name` names it in errors.
Status createComputePipeline(Device& device, VkPipelineLayout layout, const uint32_t* code, size_t bytes,
                             const char* name, VkPipeline* out);
// A set layout of bindings 0..n-1 of `types`, one descriptor each, visible to the compute stage.
Status createComputeSetLayout(Device& device, const std::vector<VkDescriptorType>& types, VkDescriptorSetLayout* out);
// A layout of one set (none when null) and one push-constant range.
Status createPipelineLayout(Device& device, VkDescriptorSetLayout set_layout, const VkPushConstantRange& push,
                            VkPipelineLayout* out);
// A layout of one set and `push_bytes` of compute push constants.
Status createComputeLayout(Device& device, VkDescriptorSetLayout set_layout, uint32_t push_bytes,
                           VkPipelineLayout* out);
// Shader writes of earlier compute passes made visible to `dst_access` at `dst_stage`.
void computeBarrier(VkCommandBuffer cmd, VkAccessFlags dst_access, VkPipelineStageFlags dst_stage);

// Destroys the handles of `device` that are not null: the pipelines, then the pipeline layouts, then the
// descriptor set layouts (the destructors of the pipeline sets).
void destroyPipelineObjects(VkDevice device, std::initializer_list<VkPipeline> pipelines,
                            std::initializer_list<VkPipelineLayout> layouts,
                            std::initializer_list<VkDescriptorSetLayout> set_layouts);

// A pool of `sets` sets holding the descriptors of `sizes` in all.
Result<VkDescriptorPool> createDescriptorPool(Device& device, uint32_t sets,
                                              std::span<const VkDescriptorPoolSize> sizes);
// A pool of `sets` sets holding `buffers` storage buffers in all.
Result<VkDescriptorPool> createStorageBufferPool(Device& device, uint32_t sets, uint32_t buffers);
// A set of `layout` from `pool` whose bindings 0..n-1 are the storage buffers `buffers`.
Result<VkDescriptorSet> allocateStorageBufferSet(Device& device, VkDescriptorPool pool, VkDescriptorSetLayout layout,
                                                 std::span<const VkDescriptorBufferInfo> buffers);

}  // namespace mcgim
