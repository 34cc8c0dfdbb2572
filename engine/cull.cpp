#include "cull.h"

#include <algorithm>
#include <cmath>

#include "cull_count_comp.spv.h"
#include "cull_scan_comp.spv.h"
#include "cull_scatter_comp.spv.h"
#include "mesh.h"
#include "pipeline.h"
#include "reconstruct.h"
#include "tile_bounds_comp.spv.h"
#include "tile_scan_comp.spv.h"
#include "tile_scatter_comp.spv.h"

namespace mcgim {

CullPipeline::~CullPipeline() {
  if (!device) return;
  for (VkPipeline p : {tile_bounds, tile_scan, tile_scatter, cull_count, cull_scan, cull_scatter})
    if (p) vkDestroyPipeline(device, p, nullptr);
  for (VkPipelineLayout l : {tile_layout, cull_layout})
    if (l) vkDestroyPipelineLayout(device, l, nullptr);
  for (VkDescriptorSetLayout l : {tile_set_layout, cull_set_layout})
    if (l) vkDestroyDescriptorSetLayout(device, l, nullptr);
}

Result<std::unique_ptr<CullPipeline>> createCullPipeline(Device& device) {
  auto p = std::make_unique<CullPipeline>();
  p->device = device.device;
  const std::vector<VkDescriptorType> tile_bindings(5, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  const std::vector<VkDescriptorType> cull_bindings(8, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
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

bool cullItem(const gpu::GpuTile& tile, const gpu::GpuInstance& instance, bool cone_allowed, const glm::mat4& view_proj,
              const glm::vec3& eye, uint32_t flags) {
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
  return true;
}

}  // namespace mcgim
