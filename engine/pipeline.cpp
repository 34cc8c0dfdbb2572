#include "pipeline.h"

#include <algorithm>
#include <string>

namespace mcgim {

Result<VkShaderModule> createShaderModule(Device& device, const uint32_t* code, size_t bytes) {
  VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  info.codeSize = bytes;
  info.pCode = code;
  VkShaderModule module = VK_NULL_HANDLE;
  VK_CHECK(vkCreateShaderModule(device.device, &info, nullptr, &module));
  return module;
}

VkResult createGraphicsPipeline(VkDevice device, VkShaderModule vert, VkShaderModule frag, VkPipelineLayout layout,
                                const PipelineTarget& target, const GraphicsPipelineDesc& desc, VkPipeline* pipeline) {
  VkPipelineShaderStageCreateInfo stages[2]{};
  stages[0].sType = stages[1].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vert;
  stages[0].pName = "main";
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = frag;
  stages[1].pName = "main";

  VkPipelineVertexInputStateCreateInfo vertex_input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  vertex_input.vertexBindingDescriptionCount = uint32_t(desc.bindings.size());
  vertex_input.pVertexBindingDescriptions = desc.bindings.empty() ? nullptr : desc.bindings.data();
  vertex_input.vertexAttributeDescriptionCount = uint32_t(desc.attributes.size());
  vertex_input.pVertexAttributeDescriptions = desc.attributes.empty() ? nullptr : desc.attributes.data();
  VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = desc.topology;
  VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.polygonMode = desc.polygon_mode;
  raster.cullMode = desc.cull_mode;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.depthBiasEnable = desc.depth_bias != DepthBias::Off ? VK_TRUE : VK_FALSE;
  raster.depthBiasConstantFactor = desc.depth_bias_constant;
  raster.depthBiasSlopeFactor = desc.depth_bias_slope;
  raster.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = target.samples;
  VkPipelineDepthStencilStateCreateInfo depth_state{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  depth_state.depthTestEnable = desc.depth_test ? VK_TRUE : VK_FALSE;
  depth_state.depthWriteEnable = desc.depth_write ? VK_TRUE : VK_FALSE;
  depth_state.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
  VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend.attachmentCount = 1;
  blend.pAttachments = &desc.blend;
  const VkDynamicState dynamic_states[3] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR,
                                            VK_DYNAMIC_STATE_DEPTH_BIAS};
  VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dynamic.dynamicStateCount = desc.depth_bias == DepthBias::Dynamic ? 3 : 2;
  dynamic.pDynamicStates = dynamic_states;
  VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
  rendering.colorAttachmentCount = 1;
  rendering.pColorAttachmentFormats = &target.color;
  rendering.depthAttachmentFormat = target.depth;

  VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO,
                                    target.render_pass ? nullptr : &rendering};
  info.renderPass = target.render_pass;
  info.subpass = 0;
  info.stageCount = 2;
  info.pStages = stages;
  info.pVertexInputState = &vertex_input;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth_state;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = layout;
  return vkCreateGraphicsPipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, pipeline);
}

Status createComputePipeline(Device& device, VkPipelineLayout layout, const uint32_t* code, size_t bytes,
                             const char* name, VkPipeline* out) {
  VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  module_info.codeSize = bytes;
  module_info.pCode = code;
  VkShaderModule module = VK_NULL_HANDLE;
  VK_CHECK(vkCreateShaderModule(device.device, &module_info, nullptr, &module));
  VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module;
  info.stage.pName = "main";
  info.layout = layout;
  VkResult r = vkCreateComputePipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, out);
  vkDestroyShaderModule(device.device, module, nullptr);
  if (r != VK_SUCCESS) return vulkanError(std::string("vkCreateComputePipelines(") + name + ")", r);
  return okStatus();
}

Status createComputeSetLayout(Device& device, const std::vector<VkDescriptorType>& types, VkDescriptorSetLayout* out) {
  std::vector<VkDescriptorSetLayoutBinding> bindings(types.size());
  for (uint32_t i = 0; i < types.size(); ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType = types[i];
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  info.bindingCount = uint32_t(bindings.size());
  info.pBindings = bindings.data();
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &info, nullptr, out));
  return okStatus();
}

Status createPipelineLayout(Device& device, VkDescriptorSetLayout set_layout, const VkPushConstantRange& push,
                            VkPipelineLayout* out) {
  VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  info.setLayoutCount = set_layout ? 1 : 0;
  info.pSetLayouts = set_layout ? &set_layout : nullptr;
  info.pushConstantRangeCount = 1;
  info.pPushConstantRanges = &push;
  VK_CHECK(vkCreatePipelineLayout(device.device, &info, nullptr, out));
  return okStatus();
}

Status createComputeLayout(Device& device, VkDescriptorSetLayout set_layout, uint32_t push_bytes,
                           VkPipelineLayout* out) {
  return createPipelineLayout(device, set_layout, {VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes}, out);
}

void destroyPipelineObjects(VkDevice device, std::initializer_list<VkPipeline> pipelines,
                            std::initializer_list<VkPipelineLayout> layouts,
                            std::initializer_list<VkDescriptorSetLayout> set_layouts) {
  if (!device) return;
  for (VkPipeline p : pipelines)
    if (p) vkDestroyPipeline(device, p, nullptr);
  for (VkPipelineLayout l : layouts)
    if (l) vkDestroyPipelineLayout(device, l, nullptr);
  for (VkDescriptorSetLayout l : set_layouts)
    if (l) vkDestroyDescriptorSetLayout(device, l, nullptr);
}

void computeBarrier(VkCommandBuffer cmd, VkAccessFlags dst_access, VkPipelineStageFlags dst_stage) {
  VkMemoryBarrier b{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  b.dstAccessMask = dst_access;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, dst_stage, 0, 1, &b, 0, nullptr, 0, nullptr);
}

Result<VkDescriptorPool> createDescriptorPool(Device& device, uint32_t sets,
                                              std::span<const VkDescriptorPoolSize> sizes) {
  VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  info.maxSets = std::max(1u, sets);
  info.poolSizeCount = uint32_t(sizes.size());
  info.pPoolSizes = sizes.data();
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VK_CHECK(vkCreateDescriptorPool(device.device, &info, nullptr, &pool));
  return pool;
}

Result<VkDescriptorPool> createStorageBufferPool(Device& device, uint32_t sets, uint32_t buffers) {
  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, std::max(1u, buffers)};
  return createDescriptorPool(device, sets, {&size, 1});
}

Result<VkDescriptorSet> allocateStorageBufferSet(Device& device, VkDescriptorPool pool, VkDescriptorSetLayout layout,
                                                 std::span<const VkDescriptorBufferInfo> buffers) {
  VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  alloc.descriptorPool = pool;
  alloc.descriptorSetCount = 1;
  alloc.pSetLayouts = &layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &set));
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (uint32_t i = 0; i < buffers.size(); ++i) {
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &buffers[i];
  }
  vkUpdateDescriptorSets(device.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
  return set;
}

}  // namespace mcgim
