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
  // Bindings 0-7 storage buffers, 8 the depth pyramid (combined image sampler), 9 its OcclusionView (uniform).
  VkDescriptorSetLayout cull_set_layout = VK_NULL_HANDLE;
  VkPipelineLayout cull_layout = VK_NULL_HANDLE;
  VkPipeline cull_count = VK_NULL_HANDLE, cull_scan = VK_NULL_HANDLE, cull_scatter = VK_NULL_HANDLE;
  VkDescriptorSetLayout pyramid_set_layout = VK_NULL_HANDLE;  // 0: source (sampler), 1: level (storage image)
  VkPipelineLayout pyramid_layout = VK_NULL_HANDLE;
  VkPipeline pyramid = VK_NULL_HANDLE;
  VkPipeline pyramid_ms = VK_NULL_HANDLE;  // level 0 of a multisampled attachment (set 0 binding 0 a sampler2DMS)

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

// The depth pyramid of a depth attachment for the occlusion test (gpu::kCullOcclusion): R32F, level 0 of
// floor(width / 2) × floor(height / 2), halved (rounding down, at least 1) to 1 × 1, texel x of level k the
// farthest depth of the attachment's pixels [x · 2^(k+1), (x + 1) · 2^(k+1)), the last one of a row or column
// also those left over; kept in VK_IMAGE_LAYOUT_GENERAL.
struct DepthPyramid {
  VkDevice device = VK_NULL_HANDLE;
  uint32_t depth_width = 0, depth_height = 0;  // the attachment's; 0 for the placeholder
  VkImageView depth_view = VK_NULL_HANDLE;     // the attachment's view level 0 is built from
  Image image;
  std::vector<VkImageView> level_views;
  VkSampler sampler = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  std::vector<VkDescriptorSet> sets;  // per level: its source and itself
  Buffer view;                        // gpu::OcclusionView, host-written

  DepthPyramid() = default;
  DepthPyramid(const DepthPyramid&) = delete;
  DepthPyramid& operator=(const DepthPyramid&) = delete;
  ~DepthPyramid();
};
// The pyramid of `depth` (an attachment with SAMPLED usage), or with `depth` null a 1 × 1 placeholder that
// occludes nothing (cull.glsl's bindings 8 and 9 need one).
Result<std::unique_ptr<DepthPyramid>> createDepthPyramid(Device& device, const CullPipeline& pipeline,
                                                         const Image* depth);
// After a rendering has written `depth` (in `depth_layout`): `depth` to SHADER_READ_ONLY_OPTIMAL, then every level
// (level 0 from every sample of a multisampled `depth`), then a barrier to the next frame's cull passes.
void recordDepthPyramid(VkCommandBuffer cmd, const CullPipeline& pipeline, const DepthPyramid& pyramid,
                        const Image& depth, VkImageLayout depth_layout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
// Once the frame that built the pyramid has completed: the view it was seen from (valid from then on), or none.
void setPyramidView(DepthPyramid& pyramid, const glm::mat4* view_proj);

// The frustum planes of `view_proj` as cull.glsl computes them (x ≥ −w, x ≤ w, y ≥ −w, y ≤ w, z ≥ 0, z ≤ w;
// normalized; inside where dot(xyz, p) + w ≥ 0).
std::array<glm::vec4, 6> frustumPlanes(const glm::mat4& view_proj);
// A depth pyramid read back to the host (tests): its view and every level, level 0 first, row-major.
struct HostPyramid {
  gpu::OcclusionView view{};
  std::vector<std::vector<float>> levels;
  std::vector<std::pair<uint32_t, uint32_t>> sizes;
};
// CPU reference of cull.glsl's occluded (a world-space sphere).
bool occludedCpu(const HostPyramid& pyramid, const glm::vec3& centre, float radius);
// CPU reference of cull.glsl's itemVisible: whether `tile` of `instance` survives with `flags`
// (gpu::kCullFrustum | gpu::kCullCone | gpu::kCullOcclusion) seen from `eye` through `view_proj`; the cone test
// only when `cone_allowed`, the occlusion test only with `pyramid`.
bool cullItem(const gpu::GpuTile& tile, const gpu::GpuInstance& instance, bool cone_allowed, const glm::mat4& view_proj,
              const glm::vec3& eye, uint32_t flags, const HostPyramid* pyramid = nullptr);

}  // namespace mcgim
