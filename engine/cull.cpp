#include "cull.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cull_count_comp.spv.h"
#include "cull_scan_comp.spv.h"
#include "cull_scatter_comp.spv.h"
#include "depth_pyramid_comp.spv.h"
#include "depth_pyramid_ms_comp.spv.h"
#include "mesh.h"
#include "pipeline.h"
#include "reconstruct.h"
#include "tile_bounds_comp.spv.h"
#include "tile_scan_comp.spv.h"
#include "tile_scatter_comp.spv.h"

namespace mcgim {

CullPipeline::~CullPipeline() {
  if (!device) return;
  for (VkPipeline p : {tile_bounds, tile_scan, tile_scatter, cull_count, cull_scan, cull_scatter, pyramid, pyramid_ms})
    if (p) vkDestroyPipeline(device, p, nullptr);
  for (VkPipelineLayout l : {tile_layout, cull_layout, pyramid_layout})
    if (l) vkDestroyPipelineLayout(device, l, nullptr);
  for (VkDescriptorSetLayout l : {tile_set_layout, cull_set_layout, pyramid_set_layout})
    if (l) vkDestroyDescriptorSetLayout(device, l, nullptr);
}

Result<std::unique_ptr<CullPipeline>> createCullPipeline(Device& device) {
  auto p = std::make_unique<CullPipeline>();
  p->device = device.device;
  const std::vector<VkDescriptorType> tile_bindings(5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  std::vector<VkDescriptorType> cull_bindings(8, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  cull_bindings.push_back(VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER);
  cull_bindings.push_back(VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER);
  Status st = createComputeSetLayout(device, tile_bindings, &p->tile_set_layout);
  if (st) st = createComputeLayout(device, p->tile_set_layout, sizeof(gpu::TileParams), &p->tile_layout);
  if (st)
    st = createComputePipeline(device, p->tile_layout, kTileBoundsCompSpv, sizeof(kTileBoundsCompSpv),
                               "tile_bounds.comp", &p->tile_bounds);
  if (st)
    st = createComputePipeline(device, p->tile_layout, kTileScanCompSpv, sizeof(kTileScanCompSpv), "tile_scan.comp",
                               &p->tile_scan);
  if (st)
    st = createComputePipeline(device, p->tile_layout, kTileScatterCompSpv, sizeof(kTileScatterCompSpv),
                               "tile_scatter.comp", &p->tile_scatter);
  if (st) st = createComputeSetLayout(device, cull_bindings, &p->cull_set_layout);
  if (st) st = createComputeLayout(device, p->cull_set_layout, sizeof(gpu::CullParams), &p->cull_layout);
  if (st)
    st = createComputePipeline(device, p->cull_layout, kCullCountCompSpv, sizeof(kCullCountCompSpv), "cull_count.comp",
                               &p->cull_count);
  if (st)
    st = createComputePipeline(device, p->cull_layout, kCullScanCompSpv, sizeof(kCullScanCompSpv), "cull_scan.comp",
                               &p->cull_scan);
  if (st)
    st = createComputePipeline(device, p->cull_layout, kCullScatterCompSpv, sizeof(kCullScatterCompSpv),
                               "cull_scatter.comp", &p->cull_scatter);
  if (st)
    st = createComputeSetLayout(device, {VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE},
                                &p->pyramid_set_layout);
  if (st) st = createComputeLayout(device, p->pyramid_set_layout, sizeof(gpu::PyramidParams), &p->pyramid_layout);
  if (st)
    st = createComputePipeline(device, p->pyramid_layout, kDepthPyramidCompSpv, sizeof(kDepthPyramidCompSpv),
                               "depth_pyramid.comp", &p->pyramid);
  if (st)
    st = createComputePipeline(device, p->pyramid_layout, kDepthPyramidMsCompSpv, sizeof(kDepthPyramidMsCompSpv),
                               "depth_pyramid_ms.comp", &p->pyramid_ms);
  if (!st) return st.error();
  return p;
}

float surfaceOrientation(const GeometryImage& image) {
  const Mesh mesh = reconstructionMesh(image, true);
  if (mesh.faces.empty()) return 0.0f;
  const MeshStats stats = measureMesh(mesh);
  if (stats.boundary_edges > 0 || stats.nonmanifold_edges > 0) return 0.0f;
  const Vec3 c = stats.bbox.center();  // volumes about the centre: no cancellation far from the origin
  double volume = 0;
  for (const Face& f : mesh.faces) {
    const Vec3 a = mesh.positions[f[0]] - c, b = mesh.positions[f[1]] - c, d = mesh.positions[f[2]] - c;
    volume += dot(a, cross(b, d));
  }
  return volume > 0 ? 1.0f : volume < 0 ? -1.0f : 0.0f;
}

namespace {

// The tile passes' buffers and set; destroyed with it.
struct TileWork {
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  Buffer grid_tiles, total;
  ~TileWork() {
    if (pool) vkDestroyDescriptorPool(device, pool, nullptr);
  }
};

void dispatchTiles(VkCommandBuffer cmd, const CullPipeline& pipeline, const TileWork& work,
                   const gpu::TileParams& params, VkPipeline pass, uint32_t groups) {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pass);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.tile_layout, 0, 1, &work.set, 0, nullptr);
  vkCmdPushConstants(cmd, pipeline.tile_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
  vkCmdDispatch(cmd, groups, 1, 1);
}

// The set of the tile passes: vertices, fixed indices, every grid tile, the tiled indices, the total.
Status createTileSet(Device& device, const CullPipeline& pipeline, const GpuMcgim& mcgim, const Buffer& tiled,
                     TileWork* work) {
  auto pool = createStorageBufferPool(device, 1, 5);
  if (!pool) return pool.error();
  work->device = device.device;
  work->pool = *pool;
  const VkDescriptorBufferInfo buffers[5] = {{mcgim.vertices.buffer, 0, VK_WHOLE_SIZE},
                                             {mcgim.indices.buffer, 0, VK_WHOLE_SIZE},
                                             {work->grid_tiles.buffer, 0, VK_WHOLE_SIZE},
                                             {tiled.buffer, 0, VK_WHOLE_SIZE},
                                             {work->total.buffer, 0, VK_WHOLE_SIZE}};
  auto set = allocateStorageBufferSet(device, work->pool, pipeline.tile_set_layout, buffers);
  if (!set) return set.error();
  work->set = *set;
  return okStatus();
}

// Keeps the non-empty tiles of `grid` in `out` and uploads them.
Status keepNonEmptyTiles(Device& device, const std::vector<gpu::GpuTile>& grid, GpuTiles* out) {
  for (uint32_t t = 0; t < grid.size(); ++t) {
    if (grid[t].index_count == 0) continue;
    out->tiles.push_back(grid[t]);
    out->grid_tile.push_back(t);
  }
  const size_t bytes = std::max<size_t>(1, out->tiles.size()) * sizeof(gpu::GpuTile);
  auto buffer = createBuffer(device, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                             MemoryUse::Device);
  if (!buffer) return buffer.error();
  out->tile_buffer = std::move(*buffer);
  if (out->tiles.empty()) return okStatus();
  return uploadBuffer(device, out->tile_buffer, out->tiles.data(), out->tiles.size() * sizeof(gpu::GpuTile));
}

}  // namespace

Result<std::unique_ptr<GpuTiles>> buildTiles(Device& device, const CullPipeline& pipeline, const GpuMcgim& mcgim,
                                             float orientation) {
  const VkDeviceSize range = device.properties.limits.maxStorageBufferRange;
  if (mcgim.vertices.size > range || mcgim.indices.size > range || mcgim.index_count == 0)
    return makeError(ErrorCode::BadInput, "an MCGIM of " + std::to_string(mcgim.width) + "x" +
                                              std::to_string(mcgim.height) + " samples cannot be tiled for culling");
  auto out = std::make_unique<GpuTiles>();
  out->tiles_x = (mcgim.width - 2) / MCGIM_TILE_QUADS + 1;
  out->tiles_y = (mcgim.height - 2) / MCGIM_TILE_QUADS + 1;
  const uint32_t tile_count = out->tiles_x * out->tiles_y;
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  TileWork work;
  auto grid = createBuffer(device, VkDeviceSize(tile_count) * sizeof(gpu::GpuTile), storage, MemoryUse::Device);
  if (!grid) return grid.error();
  work.grid_tiles = std::move(*grid);
  auto total = createBuffer(device, sizeof(uint32_t), storage, MemoryUse::Device);
  if (!total) return total.error();
  work.total = std::move(*total);
  auto tiled = createBuffer(device, mcgim.indices.size, storage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, MemoryUse::Device);
  if (!tiled) return tiled.error();
  out->indices = std::move(*tiled);
  if (Status st = createTileSet(device, pipeline, mcgim, out->indices, &work); !st) return st.error();
  const gpu::TileParams params{mcgim.width, mcgim.height, out->tiles_x, tile_count, orientation, 0, 0, 0};
  Status st = submitAndWait(device, [&](VkCommandBuffer cmd) {
    const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    dispatchTiles(cmd, pipeline, work, params, pipeline.tile_bounds, tile_count);
    computeBarrier(cmd, rw, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
    dispatchTiles(cmd, pipeline, work, params, pipeline.tile_scan, 1);
    computeBarrier(cmd, rw, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
    dispatchTiles(cmd, pipeline, work, params, pipeline.tile_scatter, tile_count);
    computeBarrier(cmd, VK_ACCESS_INDEX_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT,
                   VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
  });
  if (!st) return st.error();
  std::vector<gpu::GpuTile> all(tile_count);
  if (st = readBuffer(device, work.grid_tiles, all.data(), all.size() * sizeof(gpu::GpuTile)); !st) return st.error();
  if (st = readBuffer(device, work.total, &out->index_count, sizeof(uint32_t)); !st) return st.error();
  if (st = keepNonEmptyTiles(device, all, out.get()); !st) return st.error();
  return out;
}

DepthPyramid::~DepthPyramid() {
  if (!device) return;
  if (pool) vkDestroyDescriptorPool(device, pool, nullptr);
  for (VkImageView v : level_views) vkDestroyImageView(device, v, nullptr);
  if (sampler) vkDestroySampler(device, sampler, nullptr);
}

namespace {

// The pyramid's image (every level in GENERAL), one view a level, the sampler and the view buffer.
Status createPyramidImage(Device& device, uint32_t width, uint32_t height, DepthPyramid* p) {
  uint32_t levels = 1;  // Vulkan's full chain: level k is max(1, floor(size / 2^k))
  for (uint32_t side = std::max(width, height); side > 1; side /= 2) ++levels;
  auto image = createImage(device, width, height, VK_FORMAT_R32_SFLOAT,
                           VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                           VK_SAMPLE_COUNT_1_BIT, levels);
  if (!image) return image.error();
  p->image = std::move(*image);
  for (uint32_t k = 0; k < levels; ++k) {
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.image = p->image.image;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view.format = VK_FORMAT_R32_SFLOAT;
    view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, k, 1, 0, 1};
    VkImageView v = VK_NULL_HANDLE;
    VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &v));
    p->level_views.push_back(v);
  }
  VkSamplerCreateInfo sampler{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  sampler.magFilter = sampler.minFilter = VK_FILTER_NEAREST;
  sampler.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  sampler.addressModeU = sampler.addressModeV = sampler.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  sampler.maxLod = float(levels);
  VK_CHECK(vkCreateSampler(device.device, &sampler, nullptr, &p->sampler));
  auto view = createBuffer(device, sizeof(gpu::OcclusionView), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, MemoryUse::Upload);
  if (!view) return view.error();
  p->view = std::move(*view);
  setPyramidView(*p, nullptr);
  return submitAndWait(device, [&](VkCommandBuffer cmd) {
    transitionImage(cmd, p->image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                    VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  });
}

// Per level, the set of its source (the attachment for level 0, else the level below) and itself.
Status createPyramidSets(Device& device, const CullPipeline& pipeline, const Image& depth, DepthPyramid* p) {
  const uint32_t levels = uint32_t(p->level_views.size());
  const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, levels},
                                         {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, levels}};
  auto pool = createDescriptorPool(device, levels, sizes);
  if (!pool) return pool.error();
  p->pool = *pool;
  for (uint32_t k = 0; k < levels; ++k) {
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = p->pool;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &pipeline.pyramid_set_layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, &set));
    const VkDescriptorImageInfo source =
        k == 0 ? VkDescriptorImageInfo{p->sampler, depth.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}
               : VkDescriptorImageInfo{p->sampler, p->level_views[k - 1], VK_IMAGE_LAYOUT_GENERAL};
    const VkDescriptorImageInfo level{VK_NULL_HANDLE, p->level_views[k], VK_IMAGE_LAYOUT_GENERAL};
    VkWriteDescriptorSet writes[2]{};
    for (uint32_t b = 0; b < 2; ++b) {
      writes[b] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
      writes[b].dstSet = set;
      writes[b].dstBinding = b;
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = b == 0 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
      writes[b].pImageInfo = b == 0 ? &source : &level;
    }
    vkUpdateDescriptorSets(device.device, 2, writes, 0, nullptr);
    p->sets.push_back(set);
  }
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<DepthPyramid>> createDepthPyramid(Device& device, const CullPipeline& pipeline,
                                                         const Image* depth) {
  auto p = std::make_unique<DepthPyramid>();
  p->device = device.device;
  if (depth) {
    p->depth_width = depth->width;
    p->depth_height = depth->height;
    p->depth_view = depth->view;
  }
  const uint32_t width = std::max(1u, p->depth_width / 2), height = std::max(1u, p->depth_height / 2);
  if (Status st = createPyramidImage(device, width, height, p.get()); !st) return st.error();
  if (depth)
    if (Status st = createPyramidSets(device, pipeline, *depth, p.get()); !st) return st.error();
  return p;
}

void recordDepthPyramid(VkCommandBuffer cmd, const CullPipeline& pipeline, const DepthPyramid& pyramid,
                        const Image& depth, VkImageLayout depth_layout) {
  transitionImage(cmd, depth, depth_layout, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                  VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT, VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                  VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT);
  // Earlier reads of the pyramid (this frame's cull passes) before it is written again.
  VkMemoryBarrier before{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  before.srcAccessMask = VK_ACCESS_SHADER_READ_BIT;
  before.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &before,
                       0, nullptr, 0, nullptr);
  uint32_t src_w = pyramid.depth_width, src_h = pyramid.depth_height;
  for (size_t k = 0; k < pyramid.sets.size(); ++k) {
    if (k < 2)
      vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE,
                        k == 0 && depth.samples > 1 ? pipeline.pyramid_ms : pipeline.pyramid);
    const gpu::PyramidParams params{src_w, src_h, std::max(1u, src_w / 2), std::max(1u, src_h / 2), depth.samples, 0,
                                    0,     0};
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pyramid_layout, 0, 1, &pyramid.sets[k], 0,
                            nullptr);
    vkCmdPushConstants(cmd, pipeline.pyramid_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    vkCmdDispatch(cmd, (params.dst_width + MCGIM_PYRAMID_GROUP - 1) / MCGIM_PYRAMID_GROUP,
                  (params.dst_height + MCGIM_PYRAMID_GROUP - 1) / MCGIM_PYRAMID_GROUP, 1);
    computeBarrier(cmd, VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
    src_w = params.dst_width;
    src_h = params.dst_height;
  }
}

void setPyramidView(DepthPyramid& pyramid, const glm::mat4* view_proj) {
  gpu::OcclusionView v{};
  if (view_proj) std::memcpy(v.view_proj.m, &(*view_proj)[0][0], sizeof(v.view_proj.m));
  v.size = {float(pyramid.depth_width), float(pyramid.depth_height), float(pyramid.image.width),
            float(pyramid.image.height)};
  v.levels = pyramid.image.levels;
  v.valid = view_proj && pyramid.depth_width > 0 ? 1u : 0u;
  std::memcpy(pyramid.view.mapped, &v, sizeof(v));
}

std::array<glm::vec4, 6> frustumPlanes(const glm::mat4& view_proj) {
  const glm::mat4 m = glm::transpose(view_proj);
  std::array<glm::vec4, 6> planes = {m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[2], m[3] - m[2]};
  for (glm::vec4& p : planes) {
    const float len = std::sqrt((p.x * p.x + p.y * p.y) + p.z * p.z);
    p = p / len;
  }
  return planes;
}

namespace {

glm::vec3 rotateByQuaternion(const gpu::vec4& q, const glm::vec3& v) {
  const glm::vec3 u(q.x, q.y, q.z);
  const glm::vec3 t = 2.0f * glm::cross(u, v);
  return v + q.w * t + glm::cross(u, t);
}

}  // namespace

bool occludedCpu(const HostPyramid& pyramid, const glm::vec3& centre, float radius) {
  const gpu::OcclusionView& v = pyramid.view;
  if (v.valid == 0) return false;
  glm::mat4 m;
  std::memcpy(&m[0][0], v.view_proj.m, sizeof(v.view_proj.m));
  glm::vec2 lo(1.0f), hi(-1.0f);
  float nearest = 1.0f;
  for (int k = 0; k < 8; ++k) {
    const glm::vec3 corner =
        centre + radius * glm::vec3(k & 1 ? 1.0f : -1.0f, k & 2 ? 1.0f : -1.0f, k & 4 ? 1.0f : -1.0f);
    const glm::vec4 clip = m * glm::vec4(corner, 1.0f);
    if (!(clip.w > 0.0f) || !(clip.z >= 0.0f)) return false;
    const glm::vec3 ndc = glm::vec3(clip) / clip.w;
    lo = glm::min(lo, glm::vec2(ndc));
    hi = glm::max(hi, glm::vec2(ndc));
    nearest = std::min(nearest, ndc.z);
  }
  if (lo.x < -1.0f || lo.y < -1.0f || hi.x > 1.0f || hi.y > 1.0f) return false;
  const glm::vec2 size(v.size.x, v.size.y);
  const glm::ivec2 a(glm::clamp(glm::floor((lo * 0.5f + 0.5f) * size), glm::vec2(0.0f), size - 1.0f));
  const glm::ivec2 b(glm::clamp(glm::floor((hi * 0.5f + 0.5f) * size), glm::vec2(0.0f), size - 1.0f));
  int level = 0;
  while (level + 1 < int(v.levels) &&
         ((b.x >> (level + 1)) - (a.x >> (level + 1)) > 1 || (b.y >> (level + 1)) - (a.y >> (level + 1)) > 1))
    ++level;
  const glm::ivec2 last(int(pyramid.sizes[level].first) - 1, int(pyramid.sizes[level].second) - 1);
  const glm::ivec2 ta = glm::min(a >> (level + 1), last), tb = glm::min(b >> (level + 1), last);
  if (tb.x - ta.x > 3 || tb.y - ta.y > 3) return false;
  float farthest = 0.0f;
  for (int y = ta.y; y <= tb.y; ++y)
    for (int x = ta.x; x <= tb.x; ++x)
      farthest = std::max(farthest, pyramid.levels[level][size_t(y) * pyramid.sizes[level].first + size_t(x)]);
  return nearest > farthest;
}

bool cullItem(const gpu::GpuTile& tile, const gpu::GpuInstance& instance, bool cone_allowed, const glm::mat4& view_proj,
              const glm::vec3& eye, uint32_t flags, const HostPyramid* pyramid) {
  if (tile.index_count == 0) return false;
  const float scale = instance.translation_scale.w;
  const glm::vec3 translation(instance.translation_scale.x, instance.translation_scale.y, instance.translation_scale.z);
  const glm::vec3 centre =
      rotateByQuaternion(instance.rotation, glm::vec3(tile.sphere.x, tile.sphere.y, tile.sphere.z) * scale) +
      translation;
  const float radius = tile.sphere.w * scale;
  if (flags & gpu::kCullFrustum) {
    for (const glm::vec4& plane : frustumPlanes(view_proj)) {
      const float distance = (plane.x * centre.x + plane.y * centre.y) + (plane.z * centre.z + plane.w);
      if (distance < -radius) return false;
    }
  }
  if ((flags & gpu::kCullCone) && cone_allowed && tile.cone.w != gpu::kNoCone) {
    const glm::vec3 axis = rotateByQuaternion(instance.rotation, glm::vec3(tile.cone.x, tile.cone.y, tile.cone.z));
    const glm::vec3 d = centre - eye;
    const float along = (axis.x * d.x + axis.y * d.y) + axis.z * d.z;
    const float sine = std::sqrt(std::max(0.0f, 1.0f - tile.cone.w * tile.cone.w));
    const float facing = along * tile.cone.w - glm::length(glm::cross(axis, d)) * sine;
    if (facing > radius) return false;
  }
  if ((flags & gpu::kCullOcclusion) && pyramid && occludedCpu(*pyramid, centre, radius)) return false;
  return true;
}

}  // namespace mcgim
