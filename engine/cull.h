// Tiles of an expanded MCGIM and their culling. The grid splits for free into tiles of
// MCGIM_TILE_QUADS × MCGIM_TILE_QUADS quads (a meshlet without index data of its own): at upload three compute
// passes (shaders/tile_*.comp) give each tile a bounding sphere and a normal cone from the expanded vertices and
// pack its triangles, tile after tile, into a tiled index buffer; every frame three more
// (shaders/cull_*.comp) drop the (instance, tile) items outside the view frustum or facing away and write one
// draw per run of surviving tiles for vkCmdDrawIndexedIndirectCount. Both are deterministic (no atomics), so
// a frame's draws are the same every time. cullItem is the CPU reference of the GPU test.
#pragma once

#include <glm/glm.hpp>
#include <memory>
#include <vector>

#include "device.h"
#include "expand.h"
#include "resources.h"
#include "shared.h"

namespace mcgim {

struct CullPipeline {
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorSetLayout tile_set_layout = VK_NULL_HANDLE;
  VkPipelineLayout tile_layout = VK_NULL_HANDLE;
  VkPipeline tile_bounds = VK_NULL_HANDLE, tile_scan = VK_NULL_HANDLE, tile_scatter = VK_NULL_HANDLE;
  VkDescriptorSetLayout cull_set_layout = VK_NULL_HANDLE;
  VkPipelineLayout cull_layout = VK_NULL_HANDLE;
  VkPipeline cull_count = VK_NULL_HANDLE, cull_scan = VK_NULL_HANDLE, cull_scatter = VK_NULL_HANDLE;

  CullPipeline() = default;
  CullPipeline(const CullPipeline&) = delete;
  CullPipeline& operator=(const CullPipeline&) = delete;
  ~CullPipeline();
};
Result<std::unique_ptr<CullPipeline>> createCullPipeline(Device& device);

// Which side of `image`'s reconstruction is outside: +1 when it is a closed surface (every welded edge has two
// triangles) with a positive signed volume (counter-clockwise triangles face out), −1 when closed with a
// negative one, 0 when it is not closed (its back faces can show: no tile is dropped for facing away).
float surfaceOrientation(const GeometryImage& image);

// The tiles of one expanded MCGIM: only the non-empty ones, in grid order (row-major tiles), so that the
// triangles of consecutive tiles are adjacent in `indices`.
struct GpuTiles {
  uint32_t tiles_x = 0, tiles_y = 0;
  std::vector<gpu::GpuTile> tiles;  // host copy of `tile_buffer`
  std::vector<uint32_t> grid_tile;  // each tile's index ty * tiles_x + tx in the grid
  Buffer tile_buffer;               // gpu::GpuTile per tile
  Buffer indices;                   // the tiles' triangles (usage INDEX)
  uint32_t index_count = 0;         // = the MCGIM's triangles × 3
};
// Runs the tile passes on `mcgim` (expanded) with the orientation of surfaceOrientation. ErrorCode::BadInput
// when its vertices or fixed indices exceed one storage-buffer range (no culling for such an image).
Result<std::unique_ptr<GpuTiles>> buildTiles(Device& device, const CullPipeline& pipeline, const GpuMcgim& mcgim,
                                             float orientation);

// The frustum planes of `view_proj` as cull.glsl computes them (x ≥ −w, x ≤ w, y ≥ −w, y ≤ w, z ≥ 0, z ≤ w;
// normalized; inside where dot(xyz, p) + w ≥ 0).
std::array<glm::vec4, 6> frustumPlanes(const glm::mat4& view_proj);
// CPU reference of cull.glsl's itemVisible: whether `tile` of `instance` survives with `flags`
// (gpu::kCullFrustum | gpu::kCullCone) seen from `eye` through `view_proj`; the cone test only when
// `cone_allowed`.
bool cullItem(const gpu::GpuTile& tile, const gpu::GpuInstance& instance, bool cone_allowed, const glm::mat4& view_proj,
              const glm::vec3& eye, uint32_t flags);

}  // namespace mcgim
