#include "gpu_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "mesh_frag.spv.h"
#include "pipeline.h"
#include "scene_vert.spv.h"

namespace mcgim {

static_assert(sizeof(gpu::CullCounts) == 16);

Box3 transformBox(const Box3& bounds, const gpu::GpuInstance& t) {
  Box3 out;
  if (bounds.empty()) return out;
  const Vec3 u{t.rotation.x, t.rotation.y, t.rotation.z};
  const double w = t.rotation.w, s = t.translation_scale.w;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p{corner & 1 ? bounds.hi.x : bounds.lo.x, corner & 2 ? bounds.hi.y : bounds.lo.y,
                 corner & 4 ? bounds.hi.z : bounds.lo.z};
    const Vec3 v = p * s;
    const Vec3 c = cross(u, v) * 2.0;
    const Vec3 r = v + c * w + cross(u, c);
    out.add(r + Vec3{t.translation_scale.x, t.translation_scale.y, t.translation_scale.z});
  }
  return out;
}

GpuScene::~GpuScene() {
  if (device && pool) vkDestroyDescriptorPool(device, pool, nullptr);
}

ScenePipelines::~ScenePipelines() {
  destroyPipelineObjects(device, {fill, fill_outward, fill_inward, lines}, {layout}, {set_layout});
}

namespace {

// Uploads, expands and tiles every level of `levels` into `asset`.
Status uploadAsset(Device& device, const ExpandPipeline& expand, const CullPipeline& cull,
                   const std::vector<GeometryImage>& levels, GpuSceneAsset* asset) {
  if (levels.empty()) return makeError(ErrorCode::BadInput, "a scene asset has no level");
  for (const GeometryImage& level : levels)
    if (expandIndexCount(level) == 0 || countDefined(level) < 3)
      return makeError(ErrorCode::BadInput, "MCGIM " + level.source + " has no triangles to render");
  UploadOptions upload;
  upload.compact = false;  // scenes draw the tiled indices
  auto chain = uploadMcgimChain(device, expand, levels, upload);
  if (!chain) return chain.error();
  asset->chain = std::move(*chain);
  if (Status st = expandChain(device, expand, *asset->chain); !st) return st;
  asset->orientation = surfaceOrientation(levels[0]);
  for (const auto& level : asset->chain->levels) {
    auto tiles = buildTiles(device, cull, *level, asset->orientation);
    if (!tiles) return tiles.error();
    asset->tiles.push_back(std::move(*tiles));
  }
  return okStatus();
}

// The per-frame buffers, sized for the largest frame: every instance at its level with the most tiles.
Status createFrameBuffers(Device& device, GpuScene* scene) {
  uint32_t items = 0;
  for (const SceneInstanceDesc& instance : scene->instances) {
    uint32_t most = 0;
    for (const auto& tiles : scene->assets[instance.asset].tiles) most = std::max(most, uint32_t(tiles->tiles.size()));
    items += most;
  }
  // A batch per level of each asset, twice: instances that allow the cone test and those that do not.
  for (const GpuSceneAsset& asset : scene->assets) scene->max_batches += 2 * uint32_t(asset.tiles.size());
  scene->max_items = std::max(1u, items);
  scene->max_groups = scene->max_items / MCGIM_CULL_GROUP + scene->max_batches + 1;
  const VkBufferUsageFlags storage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  const VkBufferUsageFlags indirect = storage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT;
  struct Want {
    Buffer* buffer;
    VkDeviceSize bytes;
    VkBufferUsageFlags usage;
    MemoryUse use;
  };
  const Want wants[] = {
      {&scene->lists, VkDeviceSize(std::max<size_t>(1, scene->instances.size())) * 4, storage, MemoryUse::Upload},
      {&scene->flags, VkDeviceSize(scene->max_items) * 4, storage, MemoryUse::Device},
      {&scene->groups, VkDeviceSize(scene->max_groups) * 16, storage, MemoryUse::Device},
      {&scene->offsets, VkDeviceSize(scene->max_groups) * 16, storage, MemoryUse::Device},
      {&scene->commands, VkDeviceSize(scene->max_items) * sizeof(gpu::DrawIndexedIndirect), indirect,
       MemoryUse::Device},
      {&scene->counts, VkDeviceSize(scene->max_batches) * sizeof(gpu::CullCounts), indirect, MemoryUse::Device},
      {&scene->counts_readback, VkDeviceSize(scene->max_batches) * sizeof(gpu::CullCounts),
       VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback},
  };
  for (const Want& want : wants) {
    auto buffer = createBuffer(device, want.bytes, want.usage, want.use);
    if (!buffer) return buffer.error();
    *want.buffer = std::move(*buffer);
  }
  return okStatus();
}

// Bindings 8 (the pyramid, every level) and 9 (its view) of every cull set.
void writeOcclusionBindings(Device& device, GpuScene* scene) {
  const VkDescriptorImageInfo image{scene->pyramid->sampler, scene->pyramid->image.view, VK_IMAGE_LAYOUT_GENERAL};
  const VkDescriptorBufferInfo view{scene->pyramid->view.buffer, 0, VK_WHOLE_SIZE};
  std::vector<VkWriteDescriptorSet> writes;
  for (GpuSceneAsset& asset : scene->assets)
    for (VkDescriptorSet set : asset.cull_sets)
      for (uint32_t b = 8; b < 10; ++b) {
        VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        w.dstSet = set;
        w.dstBinding = b;
        w.descriptorCount = 1;
        w.descriptorType = b == 8 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
        if (b == 8)
          w.pImageInfo = &image;
        else
          w.pBufferInfo = &view;
        writes.push_back(w);
      }
  vkUpdateDescriptorSets(device.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
}

// The pool, every level's cull set and the placeholder pyramid.
Status createCullSets(Device& device, const CullPipeline& cull, GpuScene* scene) {
  const uint32_t sets = scene->max_batches + 1;
  const VkDescriptorPoolSize sizes[3] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 8 * sets},
                                         {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, sets},
                                         {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, sets}};
  auto pool = createDescriptorPool(device, sets, sizes);
  if (!pool) return pool.error();
  scene->pool = *pool;
  for (GpuSceneAsset& asset : scene->assets)
    for (const auto& tiles : asset.tiles) {
      const VkDescriptorBufferInfo buffers[8] = {
          {tiles->tile_buffer.buffer, 0, VK_WHOLE_SIZE}, {scene->instance_buffer.buffer, 0, VK_WHOLE_SIZE},
          {scene->lists.buffer, 0, VK_WHOLE_SIZE},       {scene->flags.buffer, 0, VK_WHOLE_SIZE},
          {scene->groups.buffer, 0, VK_WHOLE_SIZE},      {scene->offsets.buffer, 0, VK_WHOLE_SIZE},
          {scene->commands.buffer, 0, VK_WHOLE_SIZE},    {scene->counts.buffer, 0, VK_WHOLE_SIZE}};
      auto set = allocateStorageBufferSet(device, scene->pool, cull.cull_set_layout, buffers);
      if (!set) return set.error();
      asset.cull_sets.push_back(*set);
    }
  auto pyramid = createDepthPyramid(device, cull, nullptr);
  if (!pyramid) return pyramid.error();
  scene->pyramid = std::move(*pyramid);
  writeOcclusionBindings(device, scene);
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<GpuScene>> uploadScene(Device& device, const ExpandPipeline& expand, const CullPipeline& cull,
                                              const std::vector<std::vector<GeometryImage>>& assets,
                                              const std::vector<SceneInstanceDesc>& instances) {
  if (!device.multi_draw_indirect)
    return makeError(ErrorCode::Vulkan, device.name() + " lacks multiDrawIndirect or drawIndirectFirstInstance");
  if (instances.empty()) return makeError(ErrorCode::BadInput, "a scene needs at least one instance");
  for (const SceneInstanceDesc& instance : instances)
    if (instance.asset >= assets.size())
      return makeError(ErrorCode::BadInput, "a scene instance refers to asset " + std::to_string(instance.asset) +
                                                " of " + std::to_string(assets.size()));
  auto scene = std::make_unique<GpuScene>();
  scene->device = device.device;
  scene->instances = instances;
  scene->assets.resize(assets.size());
  for (size_t a = 0; a < assets.size(); ++a)
    if (Status st = uploadAsset(device, expand, cull, assets[a], &scene->assets[a]); !st) return st.error();
  std::vector<gpu::GpuInstance> transforms;
  for (const SceneInstanceDesc& instance : instances) {
    transforms.push_back(instance.transform);
    scene->instance_bounds.push_back(transformBox(scene->assets[instance.asset].chain->bounds, instance.transform));
    const Box3& b = scene->instance_bounds.back();
    if (!b.empty()) scene->bounds.add(b.lo), scene->bounds.add(b.hi);
  }
  auto buffer = createBuffer(device, transforms.size() * sizeof(gpu::GpuInstance),
                             VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!buffer) return buffer.error();
  scene->instance_buffer = std::move(*buffer);
  Status st =
      uploadBuffer(device, scene->instance_buffer, transforms.data(), transforms.size() * sizeof(transforms[0]));
  if (st) st = createFrameBuffers(device, scene.get());
  if (st) st = createCullSets(device, cull, scene.get());
  if (!st) return st.error();
  return scene;
}

namespace {

// The level instance `i` is drawn at.
uint32_t instanceLevel(const GpuScene& scene, size_t i, const Camera& camera, const SceneViewOptions& options) {
  const GpuSceneAsset& asset = scene.assets[scene.instances[i].asset];
  const uint32_t last = uint32_t(asset.tiles.size() - 1);
  if (options.level != kAutoLevel) return std::min(last, uint32_t(std::max(0, options.level)));
  const double scale = scene.instances[i].transform.translation_scale.w;
  std::vector<double> errors = asset.chain->errors;
  for (double& e : errors) e *= scale;
  const Vec3 eye{camera.eye.x, camera.eye.y, camera.eye.z};
  const double distance = distanceToBounds(eye, scene.instance_bounds[i]);
  return uint32_t(std::min<size_t>(
      last, chooseLevel(errors, distance, options.fov_y, options.viewport_height, options.pixel_error)));
}

// Whether all of `box` lies beyond the near plane of `camera` (a perspective camera of this file or camera.h):
// nothing of it is clipped there, so a closed surface inside it shows only its front faces.
bool beyondNearPlane(const Box3& box, const Camera& camera) {
  if (box.empty()) return false;
  const double near_plane = double(camera.proj[3][2]) / double(camera.proj[2][2]);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::vec4 p{float(corner & 1 ? box.hi.x : box.lo.x), float(corner & 2 ? box.hi.y : box.lo.y),
                      float(corner & 4 ? box.hi.z : box.lo.z), 1.0f};
    if (!(-double((camera.view * p).z) > near_plane)) return false;
  }
  return true;
}

}  // namespace

ScenePlan planSceneFrame(const GpuScene& scene, const Camera& camera, const SceneViewOptions& options) {
  ScenePlan plan;
  plan.cull = options.cull;
  plan.cull_flags = options.cull_flags;
  plan.indirect_count = options.indirect_count;
  std::map<std::array<uint32_t, 3>, std::vector<uint32_t>> batches;  // (asset, level, cone) → instances
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const uint32_t level = instanceLevel(scene, i, camera, options);
    plan.levels.push_back(level);
    const bool cone =
        scene.assets[scene.instances[i].asset].orientation != 0 && beyondNearPlane(scene.instance_bounds[i], camera);
    batches[{scene.instances[i].asset, level, cone ? 1u : 0u}].push_back(uint32_t(i) |
                                                                         (cone ? gpu::kListConeAllowed : 0u));
  }
  uint32_t items = 0, groups = 0;
  for (const auto& [key, list] : batches) {
    SceneBatch b;
    b.asset = key[0];
    b.level = key[1];
    b.cone = key[2] != 0;
    b.list_offset = uint32_t(plan.lists.size());
    b.instance_count = uint32_t(list.size());
    b.tile_count = uint32_t(scene.assets[b.asset].tiles[b.level]->tiles.size());
    b.item_base = b.command_base = items;
    b.group_base = groups;
    items += b.items();
    groups += (b.items() + MCGIM_CULL_GROUP - 1) / MCGIM_CULL_GROUP;
    plan.lists.insert(plan.lists.end(), list.begin(), list.end());
    if (b.tile_count > 0) plan.batches.push_back(b);
  }
  return plan;
}

void writeScenePlan(GpuScene& scene, const ScenePlan& plan) {
  std::memcpy(scene.lists.mapped, plan.lists.data(), plan.lists.size() * sizeof(uint32_t));
}

Result<std::unique_ptr<ScenePipelines>> createScenePipelines(Device& device, VkFormat color, VkFormat depth,
                                                             VkRenderPass render_pass, VkSampleCountFlagBits samples) {
  auto p = std::make_unique<ScenePipelines>();
  p->device = device.device;
  VkDescriptorSetLayoutBinding binding{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  set_info.bindingCount = 1;
  set_info.pBindings = &binding;
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set_info, nullptr, &p->set_layout));
  const VkPushConstantRange push{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(gpu::DrawParams)};
  if (Status st = createPipelineLayout(device, p->set_layout, push, &p->layout); !st) return st.error();
  auto vert = createShaderModule(device, kSceneVertSpv, sizeof(kSceneVertSpv));
  if (!vert) return vert.error();
  auto frag = createShaderModule(device, kMeshFragSpv, sizeof(kMeshFragSpv));
  if (!frag) {
    vkDestroyShaderModule(device.device, *vert, nullptr);
    return frag.error();
  }
  const PipelineTarget target{render_pass, color, depth, samples};
  GraphicsPipelineDesc fill = meshFillDesc();
  VkResult r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, fill, &p->fill);
  fill.cull_mode = VK_CULL_MODE_BACK_BIT;
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, fill, &p->fill_outward);
  fill.cull_mode = VK_CULL_MODE_FRONT_BIT;
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, fill, &p->fill_inward);
  if (r == VK_SUCCESS)
    r = createGraphicsPipeline(device.device, *vert, *frag, p->layout, target, meshLinesDesc(), &p->lines);
  vkDestroyShaderModule(device.device, *vert, nullptr);
  vkDestroyShaderModule(device.device, *frag, nullptr);
  if (r != VK_SUCCESS) return vulkanError("vkCreateGraphicsPipelines(scene.vert, mesh.frag)", r);
  return p;
}

Status bindScenePipelines(Device& device, const ScenePipelines& pipelines, GpuScene& scene) {
  if (scene.draw_set) return okStatus();
  const VkDescriptorBufferInfo instances{scene.instance_buffer.buffer, 0, VK_WHOLE_SIZE};
  auto set = allocateStorageBufferSet(device, scene.pool, pipelines.set_layout, {&instances, 1});
  if (!set) return set.error();
  scene.draw_set = *set;
  return okStatus();
}

namespace {

gpu::CullParams cullParams(const SceneBatch& b, const Camera& camera, uint32_t flags, uint32_t count_index) {
  gpu::CullParams params{};
  std::memcpy(params.view_proj.m, &camera.view_proj[0][0], sizeof(params.view_proj.m));
  params.eye = {camera.eye.x, camera.eye.y, camera.eye.z, 1.0f};
  params.item_count = b.items();
  params.tile_count = b.tile_count;
  params.list_offset = b.list_offset;
  params.item_base = b.item_base;
  params.group_base = b.group_base;
  params.command_base = b.command_base;
  params.count_index = count_index;
  params.flags = flags;
  return params;
}

}  // namespace

Status attachDepthPyramid(Device& device, const CullPipeline& cull, GpuScene& scene, const Image& depth) {
  const DepthPyramid* bound = scene.pyramid.get();
  if (bound && bound->depth_view == depth.view && bound->depth_width == depth.width &&
      bound->depth_height == depth.height)
    return okStatus();
  auto pyramid = createDepthPyramid(device, cull, &depth);
  if (!pyramid) return pyramid.error();
  scene.pyramid = std::move(*pyramid);
  writeOcclusionBindings(device, &scene);
  return okStatus();
}

void recordSceneCull(VkCommandBuffer cmd, const CullPipeline& cull, const GpuScene& scene, const ScenePlan& plan,
                     const Camera& camera) {
  if (!plan.cull || plan.batches.empty()) return;
  VkMemoryBarrier before{VK_STRUCTURE_TYPE_MEMORY_BARRIER};  // the previous frame's draws and copies, host writes
  before.srcAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  before.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                       VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &before, 0, nullptr,
                       0, nullptr);
  // Zero-count draws behind the compacted ones, for devices without vkCmdDrawIndexedIndirectCount.
  vkCmdFillBuffer(cmd, scene.commands.buffer, 0, VK_WHOLE_SIZE, 0);
  VkMemoryBarrier filled{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  filled.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  filled.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &filled, 0,
                       nullptr, 0, nullptr);
  const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  const VkPipeline passes[3] = {cull.cull_count, cull.cull_scan, cull.cull_scatter};
  for (int pass = 0; pass < 3; ++pass) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, passes[pass]);
    for (uint32_t k = 0; k < plan.batches.size(); ++k) {
      const SceneBatch& b = plan.batches[k];
      const gpu::CullParams params = cullParams(b, camera, plan.cull_flags, k);
      vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, cull.cull_layout, 0, 1,
                              &scene.assets[b.asset].cull_sets[b.level], 0, nullptr);
      vkCmdPushConstants(cmd, cull.cull_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
      vkCmdDispatch(cmd, pass == 1 ? 1 : (b.items() + MCGIM_CULL_GROUP - 1) / MCGIM_CULL_GROUP, 1, 1);
    }
    if (pass < 2) computeBarrier(cmd, rw, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
  }
  computeBarrier(cmd, VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT,
                 VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
}

void recordSceneDraw(VkCommandBuffer cmd, const ScenePipelines& pipelines, const Device& device, const GpuScene& scene,
                     const ScenePlan& plan, RenderMode mode, const Camera& camera, uint32_t width, uint32_t height) {
  uint32_t charts = 1;
  for (const GpuSceneAsset& asset : scene.assets) charts = std::max(charts, asset.chain->levels[0]->chart_count);
  const gpu::DrawParams params = drawParams(camera, charts, mode);
  const MeshPasses passes{pipelines.fill, pipelines.lines, pipelines.layout, scene.draw_set};
  const bool faces = plan.cull && (plan.cull_flags & gpu::kCullFaces);
  recordMeshPasses(cmd, passes, params, mode, width, height, [&](bool lines) {
    for (uint32_t k = 0; k < plan.batches.size(); ++k) {
      const SceneBatch& b = plan.batches[k];
      const float orientation = scene.assets[b.asset].orientation;
      if (!lines) {
        // A closed surface seen from outside: its back faces never show, the rasterizer drops them too.
        VkPipeline fill = !faces || !b.cone || orientation == 0 ? pipelines.fill
                          : orientation > 0                     ? pipelines.fill_outward
                                                                : pipelines.fill_inward;
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, fill);
      }
      const GpuMcgim& level = *scene.assets[b.asset].chain->levels[b.level];
      const GpuTiles& tiles = *scene.assets[b.asset].tiles[b.level];
      const VkDeviceSize offset = 0;
      vkCmdBindVertexBuffers(cmd, 0, 1, &level.vertices.buffer, &offset);
      vkCmdBindIndexBuffer(cmd, tiles.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
      const VkDeviceSize commands = VkDeviceSize(b.command_base) * sizeof(gpu::DrawIndexedIndirect);
      const uint32_t stride = sizeof(gpu::DrawIndexedIndirect);
      if (!plan.cull) {
        for (uint32_t j = 0; j < b.instance_count; ++j)
          vkCmdDrawIndexed(cmd, tiles.index_count, 1, 0, 0, plan.lists[b.list_offset + j] & ~gpu::kListConeAllowed);
      } else if (device.draw_indirect_count && plan.indirect_count) {
        vkCmdDrawIndexedIndirectCount(cmd, scene.commands.buffer, commands, scene.counts.buffer,
                                      VkDeviceSize(k) * sizeof(gpu::CullCounts), b.items(), stride);
      } else {
        vkCmdDrawIndexedIndirect(cmd, scene.commands.buffer, commands, b.items(), stride);
      }
    }
  });
}

void recordSceneCountsCopy(VkCommandBuffer cmd, const GpuScene& scene, const ScenePlan& plan) {
  if (!plan.cull || plan.batches.empty()) return;
  VkMemoryBarrier before{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  before.srcAccessMask = VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
  before.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &before, 0,
                       nullptr, 0, nullptr);
  const VkBufferCopy region{0, 0, VkDeviceSize(plan.batches.size()) * sizeof(gpu::CullCounts)};
  vkCmdCopyBuffer(cmd, scene.counts.buffer, scene.counts_readback.buffer, 1, &region);
  VkMemoryBarrier after{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  after.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  after.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &after, 0, nullptr, 0,
                       nullptr);
}

SceneStats sceneStats(const GpuScene& scene, const ScenePlan& plan) {
  SceneStats s;
  s.instances = scene.instances.size();
  std::vector<gpu::CullCounts> counts(plan.batches.size());
  if (plan.cull && !counts.empty()) {
    // Readback memory may be non-coherent: counts_readback is read after its frame's fence.
    if (!scene.counts_readback.coherent) {
      VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
      range.memory = scene.counts_readback.memory;
      range.size = VK_WHOLE_SIZE;
      vkInvalidateMappedMemoryRanges(scene.device, 1, &range);
    }
    std::memcpy(counts.data(), scene.counts_readback.mapped, counts.size() * sizeof(gpu::CullCounts));
  }
  for (size_t k = 0; k < plan.batches.size(); ++k) {
    const SceneBatch& b = plan.batches[k];
    const GpuTiles& tiles = *scene.assets[b.asset].tiles[b.level];
    s.tiles += b.items();
    s.triangles += size_t(b.instance_count) * tiles.index_count / 3;
    s.tiles_drawn += plan.cull ? counts[k].tiles : b.items();
    s.triangles_drawn += plan.cull ? counts[k].triangles : size_t(b.instance_count) * tiles.index_count / 3;
    s.draws += plan.cull ? counts[k].draws : b.instance_count;
  }
  return s;
}

Result<std::vector<uint32_t>> readSceneFlags(Device& device, const GpuScene& scene, const ScenePlan& plan) {
  size_t items = 0;
  for (const SceneBatch& b : plan.batches) items += b.items();
  std::vector<uint32_t> flags(items);
  if (items == 0) return flags;
  if (Status st = readBuffer(device, scene.flags, flags.data(), items * sizeof(uint32_t)); !st) return st.error();
  return flags;
}

Result<std::unique_ptr<SceneRenderer>> createSceneRenderer(Engine& engine) {
  auto r = std::make_unique<SceneRenderer>();
  auto cull = createCullPipeline(*engine.device);
  if (!cull) return cull.error();
  r->cull = std::move(*cull);
  auto pipelines = createScenePipelines(*engine.device);
  if (!pipelines) return pipelines.error();
  r->pipelines = std::move(*pipelines);
  return r;
}

Status submitSceneFrame(Engine& engine, SceneRenderer& renderer, GpuScene& scene, RenderTarget& target,
                        const Camera& camera, RenderMode mode, const SceneViewOptions& options, SceneStats* stats,
                        ScenePlan* plan_out) {
  if (texturedMode(mode))
    return makeError(ErrorCode::BadUsage, std::string("a scene is not drawn in mode ") + renderModeName(mode));
  if (Status st = bindScenePipelines(*engine.device, *renderer.pipelines, scene); !st) return st;
  const bool occlusion = options.cull && (options.cull_flags & gpu::kCullOcclusion);
  if (occlusion)
    if (Status st = attachDepthPyramid(*engine.device, *renderer.cull, scene, target.depth); !st) return st;
  const ScenePlan plan = planSceneFrame(scene, camera, options);
  writeScenePlan(scene, plan);
  Status st = submitAndWait(*engine.device, [&](VkCommandBuffer cmd) {
    recordSceneCull(cmd, *renderer.cull, scene, plan, camera);
    recordBeginRendering(cmd, target);
    recordSceneDraw(cmd, *renderer.pipelines, *engine.device, scene, plan, mode, camera, target.width, target.height);
    recordEndRendering(cmd, target);
    recordSceneCountsCopy(cmd, scene, plan);
    if (occlusion) recordDepthPyramid(cmd, *renderer.cull, *scene.pyramid, target.depth);
  });
  if (!st) return st;
  setPyramidView(*scene.pyramid, occlusion ? &camera.view_proj : nullptr);
  if (stats) *stats = sceneStats(scene, plan);
  if (plan_out) *plan_out = plan;
  return okStatus();
}

Result<RenderedImage> renderSceneFrame(Engine& engine, SceneRenderer& renderer, GpuScene& scene, RenderTarget& target,
                                       const Camera& camera, RenderMode mode, const SceneViewOptions& options,
                                       SceneStats* stats, ScenePlan* plan_out) {
  Status st = submitSceneFrame(engine, renderer, scene, target, camera, mode, options, stats, plan_out);
  if (!st) return st.error();
  return readRenderTarget(*engine.device, target);
}

double nearestInstanceDistance(const GpuScene& scene, const Vec3& eye) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Box3& b : scene.instance_bounds) {
    if (b.empty()) continue;
    const Vec3 d{std::max({b.lo.x - eye.x, 0.0, eye.x - b.hi.x}), std::max({b.lo.y - eye.y, 0.0, eye.y - b.hi.y}),
                 std::max({b.lo.z - eye.z, 0.0, eye.z - b.hi.z})};
    nearest = std::min(nearest, length(d));
  }
  return std::isfinite(nearest) ? nearest : 0.0;
}

Camera lookAtCamera(const Vec3& eye, const Vec3& target, const Vec3& up, double fov_deg, double aspect,
                    const Box3& bounds, double nearest) {
  double far_plane = 0;
  for (int corner = 0; corner < 8 && !bounds.empty(); ++corner) {
    const Vec3 p{corner & 1 ? bounds.hi.x : bounds.lo.x, corner & 2 ? bounds.hi.y : bounds.lo.y,
                 corner & 4 ? bounds.hi.z : bounds.lo.z};
    far_plane = std::max(far_plane, length(p - eye));
  }
  far_plane = std::max(far_plane * 1.01, 1e-6);
  const Vec3 centre = bounds.empty() ? eye : bounds.center();
  const double outside = length(centre - eye) - 0.5 * (bounds.empty() ? 0.0 : bounds.diagonal());
  const double fov_y = std::clamp(fov_deg, 1.0, 170.0) * 3.14159265358979323846 / 180.0;
  aspect = aspect > 0 ? aspect : 1.0;
  // A point at distance d is at depth at least d · cos(the half-angle of the view's diagonal).
  const double corner = std::cos(std::atan(std::tan(0.5 * fov_y) * std::sqrt(1 + aspect * aspect)));
  const double near_plane = std::max({far_plane * 1e-4, 0.99 * corner * outside, 0.99 * corner * nearest});
  Camera cam;
  cam.eye = glm::vec3(float(eye.x), float(eye.y), float(eye.z));
  cam.target = glm::vec3(float(target.x), float(target.y), float(target.z));
  cam.view = glm::lookAtRH(cam.eye, cam.target, glm::vec3(float(up.x), float(up.y), float(up.z)));
  cam.proj = glm::perspectiveRH_ZO(float(fov_y), float(aspect), float(near_plane), float(far_plane));
  cam.proj[1][1] *= -1.0f;
  cam.view_proj = cam.proj * cam.view;
  return cam;
}

}  // namespace mcgim
