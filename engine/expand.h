// §3 MCGIM expansion on the GPU (shaders/expand.comp): the grid is uploaded as storage images (positions
// RGBA32F, or RGBA16UI codes for an image quantized to 16 bits or fewer (GeometryImage::quantization), which
// shaders/expand_q16.comp dequantizes exactly as the CPU does; chart ids R32_UINT, per-sample flags R32_UINT)
// and one compute pass writes a vertex per sample and
// a fixed layout of 6 indices per quad: vertex i = sample i = y*W + x; quad (x, y) owns indices
// [6q, 6q+6), q = y*(W-1) + x, holding the triangles of builder/reconstruct.h in its order, the rest filled
// with (u, u, u) for an undefined corner u. Dropping the triangles with a repeated index gives exactly
// reconstruct(image).triangles. Outputs larger than maxStorageBufferRange are written in row bands.
// Compaction (optional, three more passes, deterministic scans without atomics) then copies exactly those
// triangles, in the same order, into a second index buffer drawn with vkCmdDrawIndexedIndirect.
#pragma once

#include <memory>
#include <vector>

#include "device.h"
#include "geometry_image.h"
#include "resources.h"
#include "shared.h"

namespace mcgim {

// Per sample: gpu::kVertexSeam where the (defined) position equals, bit for bit, that of a sample of another
// chart (the unified samples of §4.5 zippering). Deterministic (sorted, no hashing).
std::vector<uint32_t> seamFlags(const GeometryImage& image);

// One dispatch of rows [row_begin, row_end) and the buffer ranges it binds (GPU-free, testable).
struct ExpandBand {
  uint32_t row_begin = 0, row_end = 0;
  VkDeviceSize vertex_offset = 0, vertex_range = 0;  // bytes, offset aligned to the storage alignment
  uint32_t vertex_base = 0;                          // element offset of vertex row_begin*W in that range
  VkDeviceSize index_offset = 0, index_range = 0;
  uint32_t index_base = 0;  // element offset of index 6*row_begin*(W-1)
};
// Bands covering all rows, each bound range <= max_range and offsets multiples of `alignment` (a power of
// two). Empty when even one row does not fit.
std::vector<ExpandBand> planExpandBands(uint32_t width, uint32_t height, VkDeviceSize max_range,
                                        VkDeviceSize alignment);

inline size_t expandVertexCount(const GeometryImage& image) { return image.size(); }
inline size_t expandIndexCount(const GeometryImage& image) {
  return image.width < 2 || image.height < 2 ? 0 : size_t(image.width - 1) * size_t(image.height - 1) * 6;
}

struct ExpandPipeline {
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkPipeline pipeline_q16 = VK_NULL_HANDLE;  // RGBA16UI positions; null where Device::storage_rgba16ui is false
  VkDescriptorSetLayout compact_set_layout = VK_NULL_HANDLE;
  VkPipelineLayout compact_layout = VK_NULL_HANDLE;
  VkPipeline compact_count = VK_NULL_HANDLE, compact_scan = VK_NULL_HANDLE, compact_scatter = VK_NULL_HANDLE;

  ExpandPipeline() = default;
  ExpandPipeline(const ExpandPipeline&) = delete;
  ExpandPipeline& operator=(const ExpandPipeline&) = delete;
  ~ExpandPipeline();
};
Result<std::unique_ptr<ExpandPipeline>> createExpandPipeline(Device& device);

// An MCGIM resident on the GPU: the input images and the expanded vertex/index buffers.
struct GpuMcgim {
  uint32_t width = 0, height = 0;
  uint32_t chart_count = 0;
  Box3 bounds;  // of the defined samples
  Image positions, charts, flags;
  std::optional<PositionQuantization> quantization;  // set when `positions` holds 16-bit codes on this grid
  Buffer vertices, indices;                          // usage also VERTEX/INDEX and TRANSFER_SRC/DST
  uint32_t vertex_count = 0, index_count = 0;
  std::vector<ExpandBand> bands;
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  std::vector<VkDescriptorSet> sets;  // one per band
  // Compaction outputs (empty unless UploadOptions::compact and both index buffers fit one storage range).
  bool compacted = false;
  uint32_t quad_count = 0, chunk_count = 0;
  Buffer compact_indices, chunk_counts, chunk_offsets, indirect;  // indirect: one VkDrawIndexedIndirectCommand
  VkDescriptorSet compact_set = VK_NULL_HANDLE;

  GpuMcgim() = default;
  GpuMcgim(const GpuMcgim&) = delete;
  GpuMcgim& operator=(const GpuMcgim&) = delete;
  ~GpuMcgim();
};

struct UploadOptions {
  std::vector<uint32_t> flags;         // per sample; empty: seamFlags(image)
  VkDeviceSize max_storage_range = 0;  // bytes one band binds (0: the device's maxStorageBufferRange)
  bool compact = true;                 // also compact (when the index buffers fit one storage range)
  // Positions of an image quantized to at most 16 bits uploaded as RGBA16UI codes (8 bytes a sample instead
  // of 16), where the device supports it (ExpandPipeline::pipeline_q16).
  bool quantized_positions = true;
};
// Uploads the grid and allocates the outputs (not yet expanded).
// ErrorCode::BadInput for an empty image or one larger than maxImageDimension2D; ErrorCode::Vulkan otherwise.
Result<std::unique_ptr<GpuMcgim>> uploadMcgim(Device& device, const ExpandPipeline& pipeline,
                                              const GeometryImage& image, const UploadOptions& options = {});
// The fixed-layout expansion (all bands), then a barrier to shader reads, vertex input and transfers.
void recordExpandFixed(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim);
// The compaction passes (mcgim.compacted only), then a barrier to index/indirect reads and transfers.
void recordCompact(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim);
// Both, with the barriers that order them after earlier uses of the outputs.
void recordExpand(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim);
Status expand(Device& device, const ExpandPipeline& pipeline, GpuMcgim& mcgim);

struct ExpandedMcgim {
  std::vector<gpu::GpuVertex> vertices;
  std::vector<uint32_t> indices;          // fixed layout
  std::vector<uint32_t> compact_indices;  // when compacted: the indirect command's index_count of them
  gpu::DrawIndexedIndirect indirect{};
};
Result<ExpandedMcgim> readExpanded(Device& device, const GpuMcgim& mcgim);

// The index count of the compacted triangles (reads the indirect command back; 0 when not compacted).
Result<uint32_t> readCompactIndexCount(Device& device, const GpuMcgim& mcgim);

// The triangles of an index list of expand.comp's layout, without those with a repeated index.
std::vector<std::array<uint32_t, 3>> nonDegenerateTriangles(const std::vector<uint32_t>& indices);

}  // namespace mcgim
