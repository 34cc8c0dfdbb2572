// §3 reconstruction on the GPU: upload, banded dispatch of shaders/expand.comp, readback.
#include "expand.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <tuple>

#include "compact_count_comp.spv.h"
#include "compact_scan_comp.spv.h"
#include "compact_scatter_comp.spv.h"
#include "expand_comp.spv.h"
#include "expand_q16_comp.spv.h"
#include "mcz.h"
#include "pipeline.h"

namespace mcgim {

static_assert(sizeof(gpu::DrawIndexedIndirect) == sizeof(VkDrawIndexedIndirectCommand));

std::vector<uint32_t> seamFlags(const GeometryImage& image) {
  std::vector<uint32_t> flags(image.size(), 0);
  struct Key {
    std::array<uint32_t, 3> bits;
    uint32_t chart;
    uint32_t sample;
  };
  std::vector<Key> keys;
  keys.reserve(image.size());
  for (size_t i = 0; i < image.size(); ++i) {
    if (!image.defined(i)) continue;
    Key k{};
    std::memcpy(k.bits.data(), image.position[i].data(), sizeof(k.bits));
    k.chart = image.chart[i];
    k.sample = uint32_t(i);
    keys.push_back(k);
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    return std::tie(a.bits, a.chart, a.sample) < std::tie(b.bits, b.chart, b.sample);
  });
  for (size_t begin = 0; begin < keys.size();) {
    size_t end = begin + 1;
    while (end < keys.size() && keys[end].bits == keys[begin].bits) ++end;
    if (keys[end - 1].chart != keys[begin].chart)  // sorted by chart within the group: two charts or more
      for (size_t k = begin; k < end; ++k) flags[keys[k].sample] |= gpu::kVertexSeam;
    begin = end;
  }
  return flags;
}

std::vector<ExpandBand> planExpandBands(uint32_t width, uint32_t height, VkDeviceSize max_range,
                                        VkDeviceSize alignment) {
  std::vector<ExpandBand> bands;
  if (width == 0 || height == 0 || alignment == 0 || max_range <= alignment) return bands;
  const VkDeviceSize vertex_row = VkDeviceSize(width) * sizeof(gpu::GpuVertex);
  const VkDeviceSize index_row = VkDeviceSize(width > 1 ? width - 1 : 0) * gpu::kIndicesPerQuad * sizeof(uint32_t);
  // The aligned-down offset adds less than `alignment` bytes in front of each range.
  const VkDeviceSize usable = max_range - alignment;
  VkDeviceSize rows = usable / vertex_row;
  if (index_row > 0) rows = std::min(rows, usable / index_row);
  rows = std::min<VkDeviceSize>(rows, height);
  if (rows == 0) return bands;
  const uint32_t quad_rows = height > 1 ? height - 1 : 0;
  for (uint32_t begin = 0; begin < height; begin += uint32_t(rows)) {
    ExpandBand b;
    b.row_begin = begin;
    b.row_end = uint32_t(std::min<VkDeviceSize>(height, begin + rows));
    VkDeviceSize start = VkDeviceSize(begin) * vertex_row;
    b.vertex_offset = start & ~(alignment - 1);
    b.vertex_base = uint32_t((start - b.vertex_offset) / sizeof(gpu::GpuVertex));
    b.vertex_range = (start - b.vertex_offset) + VkDeviceSize(b.row_end - b.row_begin) * vertex_row;
    uint32_t quads_end = std::min(b.row_end, quad_rows);
    if (begin < quads_end) {
      VkDeviceSize istart = VkDeviceSize(begin) * index_row;
      b.index_offset = istart & ~(alignment - 1);
      b.index_base = uint32_t((istart - b.index_offset) / sizeof(uint32_t));
      b.index_range = (istart - b.index_offset) + VkDeviceSize(quads_end - begin) * index_row;
    } else {  // no quads in this band: a small valid range the shader never writes
      b.index_offset = 0;
      b.index_base = 0;
      b.index_range = sizeof(uint32_t);
    }
    bands.push_back(b);
  }
  return bands;
}

Result<uint32_t> readCompactIndexCount(Device& device, const GpuMcgim& mcgim) {
  if (!mcgim.compacted) return 0u;
  gpu::DrawIndexedIndirect command{};
  Status st = readBuffer(device, mcgim.indirect, &command, sizeof(command));
  if (!st) return st.error();
  return command.index_count;
}

std::vector<std::array<uint32_t, 3>> nonDegenerateTriangles(const std::vector<uint32_t>& indices) {
  std::vector<std::array<uint32_t, 3>> out;
  for (size_t i = 0; i + 2 < indices.size(); i += 3) {
    uint32_t a = indices[i], b = indices[i + 1], c = indices[i + 2];
    if (a != b && b != c && a != c) out.push_back({a, b, c});
  }
  return out;
}

ExpandPipeline::~ExpandPipeline() {
  if (!device) return;
  for (VkPipeline p : {pipeline, pipeline_q16, compact_count, compact_scan, compact_scatter})
    if (p) vkDestroyPipeline(device, p, nullptr);
  if (layout) vkDestroyPipelineLayout(device, layout, nullptr);
  if (compact_layout) vkDestroyPipelineLayout(device, compact_layout, nullptr);
  if (set_layout) vkDestroyDescriptorSetLayout(device, set_layout, nullptr);
  if (compact_set_layout) vkDestroyDescriptorSetLayout(device, compact_set_layout, nullptr);
}

Result<std::unique_ptr<ExpandPipeline>> createExpandPipeline(Device& device) {
  auto p = std::make_unique<ExpandPipeline>();
  p->device = device.device;
  const VkDescriptorType image = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, buffer = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  Status st = createComputeSetLayout(device, {image, image, image, buffer, buffer}, &p->set_layout);
  if (st) st = createComputeLayout(device, p->set_layout, sizeof(gpu::ExpandParams), &p->layout);
  if (st)
    st = createComputePipeline(device, p->layout, kExpandCompSpv, sizeof(kExpandCompSpv), "expand.comp", &p->pipeline);
  if (st && device.storage_rgba16ui)
    st = createComputePipeline(device, p->layout, kExpandQ16CompSpv, sizeof(kExpandQ16CompSpv), "expand_q16.comp",
                               &p->pipeline_q16);
  if (st) st = createComputeSetLayout(device, {buffer, buffer, buffer, buffer, buffer}, &p->compact_set_layout);
  if (st) st = createComputeLayout(device, p->compact_set_layout, sizeof(gpu::CompactParams), &p->compact_layout);
  if (st)
    st = createComputePipeline(device, p->compact_layout, kCompactCountCompSpv, sizeof(kCompactCountCompSpv),
                               "compact_count.comp", &p->compact_count);
  if (st)
    st = createComputePipeline(device, p->compact_layout, kCompactScanCompSpv, sizeof(kCompactScanCompSpv),
                               "compact_scan.comp", &p->compact_scan);
  if (st)
    st = createComputePipeline(device, p->compact_layout, kCompactScatterCompSpv, sizeof(kCompactScatterCompSpv),
                               "compact_scatter.comp", &p->compact_scatter);
  if (!st) return st.error();
  return p;
}

GpuMcgim::~GpuMcgim() {
  if (device && pool) vkDestroyDescriptorPool(device, pool, nullptr);
}

namespace {

// ErrorCode::BadInput for an image the device cannot hold: empty, a side over maxImageDimension2D, arrays that
// do not match its size, 2^32 samples or more.
Status checkUploadable(const Device& device, const GeometryImage& image) {
  const uint32_t max_dim = device.properties.limits.maxImageDimension2D;
  if (image.width <= 0 || image.height <= 0)
    return makeError(ErrorCode::BadInput,
                     "MCGIM is empty (" + std::to_string(image.width) + "x" + std::to_string(image.height) + ")");
  if (uint32_t(image.width) > max_dim || uint32_t(image.height) > max_dim)
    return makeError(ErrorCode::BadInput, "MCGIM " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                              " exceeds the device's maxImageDimension2D " + std::to_string(max_dim));
  if (image.position.size() != image.size() || image.chart.size() != image.size())
    return makeError(ErrorCode::BadInput, "MCGIM arrays do not match its size");
  if (image.size() >= (size_t(1) << 32)) return makeError(ErrorCode::BadInput, "MCGIM has 2^32 samples or more");
  return okStatus();
}

// The bytes one band may bind: maxStorageBufferRange, or less when options.max_storage_range says so.
VkDeviceSize storageRange(const Device& device, const UploadOptions& options) {
  VkDeviceSize range = device.properties.limits.maxStorageBufferRange;
  if (options.max_storage_range > 0) range = std::min(range, options.max_storage_range);
  return range;
}

// m's sizes, bounds and bands; ErrorCode::BadInput when one row does not fit `range`.
Status planGpuMcgim(const Device& device, const GeometryImage& image, VkDeviceSize range, GpuMcgim* m) {
  m->width = uint32_t(image.width);
  m->height = uint32_t(image.height);
  m->chart_count = image.chart_count;
  m->bounds = definedBounds(image);
  m->vertex_count = uint32_t(expandVertexCount(image));
  m->index_count = uint32_t(expandIndexCount(image));
  m->bands = planExpandBands(m->width, m->height, range,
                             std::max<VkDeviceSize>(device.properties.limits.minStorageBufferOffsetAlignment, 4));
  if (m->bands.empty())
    return makeError(ErrorCode::BadInput, "MCGIM rows of " + std::to_string(image.width) +
                                              " samples exceed the device's maxStorageBufferRange");
  return okStatus();
}

// The three input images (positions as 16-bit codes when m->quantization is set, else RGBA32F; charts; flags).
Status createInputImages(Device& device, GpuMcgim* m) {
  const VkImageUsageFlags usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  const uint32_t w = m->width, h = m->height;
  auto positions =
      createImage(device, w, h, m->quantization ? VK_FORMAT_R16G16B16A16_UINT : VK_FORMAT_R32G32B32A32_SFLOAT, usage);
  if (!positions) return positions.error();
  m->positions = std::move(*positions);
  auto charts = createImage(device, w, h, VK_FORMAT_R32_UINT, usage);
  if (!charts) return charts.error();
  m->charts = std::move(*charts);
  auto flag_image = createImage(device, w, h, VK_FORMAT_R32_UINT, usage);
  if (!flag_image) return flag_image.error();
  m->flags = std::move(*flag_image);
  return okStatus();
}

// Fills the positions image: quantizeCoordinate codes (0 where undefined), or xyz with w = 1.
Status uploadPositions(Device& device, const GeometryImage& image, GpuMcgim* m) {
  if (const auto& q = m->quantization) {
    std::vector<uint16_t> codes(image.size() * 4, 0);
    for (size_t i = 0; i < image.size(); ++i)
      if (image.defined(i))
        for (size_t k = 0; k < 3; ++k)
          codes[4 * i + k] = uint16_t(quantizeCoordinate(image.position[i][k], q->origin[k], q->step, q->bits));
    return uploadImage(device, m->positions, codes.data(), codes.size() * sizeof(uint16_t), VK_IMAGE_LAYOUT_GENERAL);
  }
  std::vector<float> rgba(image.size() * 4);
  for (size_t i = 0; i < image.size(); ++i) {
    std::memcpy(&rgba[4 * i], image.position[i].data(), 3 * sizeof(float));
    rgba[4 * i + 3] = 1.0f;
  }
  return uploadImage(device, m->positions, rgba.data(), rgba.size() * sizeof(float), VK_IMAGE_LAYOUT_GENERAL);
}

// Fills the three input images (left in layout GENERAL).
Status uploadInputs(Device& device, const GeometryImage& image, const std::vector<uint32_t>& flags, GpuMcgim* m) {
  Status st = uploadPositions(device, image, m);
  if (!st) return st.error();
  st = uploadImage(device, m->charts, image.chart.data(), image.size() * sizeof(uint32_t), VK_IMAGE_LAYOUT_GENERAL);
  if (!st) return st.error();
  return uploadImage(device, m->flags, flags.data(), flags.size() * sizeof(uint32_t), VK_IMAGE_LAYOUT_GENERAL);
}

// The fixed-layout outputs: vertices, and indices (at least 256 bytes).
Status createOutputBuffers(Device& device, GpuMcgim* m) {
  const VkBufferUsageFlags out_usage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  auto vertices = createBuffer(device, VkDeviceSize(m->vertex_count) * sizeof(gpu::GpuVertex),
                               out_usage | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, MemoryUse::Device);
  if (!vertices) return vertices.error();
  m->vertices = std::move(*vertices);
  auto indices = createBuffer(device, std::max<VkDeviceSize>(VkDeviceSize(m->index_count) * sizeof(uint32_t), 256),
                              out_usage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, MemoryUse::Device);
  if (!indices) return indices.error();
  m->indices = std::move(*indices);
  return okStatus();
}

// The compaction's counts and, when m->compacted, its buffers: compacted indices, per-chunk counts and
// offsets, the indirect command.
Status createCompactBuffers(Device& device, bool compact, VkDeviceSize range, GpuMcgim* m) {
  m->quad_count = uint32_t(m->index_count / gpu::kIndicesPerQuad);
  const VkDeviceSize chunk_quads = MCGIM_COMPACT_GROUP * MCGIM_COMPACT_QUADS;
  m->chunk_count = uint32_t((m->quad_count + chunk_quads - 1) / chunk_quads);
  m->compacted = compact && m->quad_count > 0 && m->indices.size <= range;
  if (!m->compacted) return okStatus();
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  auto compact_indices =
      createBuffer(device, m->indices.size, storage | VK_BUFFER_USAGE_INDEX_BUFFER_BIT, MemoryUse::Device);
  if (!compact_indices) return compact_indices.error();
  m->compact_indices = std::move(*compact_indices);
  auto counts = createBuffer(device, VkDeviceSize(m->chunk_count) * 4, storage, MemoryUse::Device);
  if (!counts) return counts.error();
  m->chunk_counts = std::move(*counts);
  auto offsets = createBuffer(device, VkDeviceSize(m->chunk_count) * 4, storage, MemoryUse::Device);
  if (!offsets) return offsets.error();
  m->chunk_offsets = std::move(*offsets);
  auto indirect = createBuffer(device, sizeof(gpu::DrawIndexedIndirect), storage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT,
                               MemoryUse::Device);
  if (!indirect) return indirect.error();
  m->indirect = std::move(*indirect);
  return okStatus();
}

// m->pool (one set per band, and the compaction's) and the band sets: bindings 0-2 the input images, 3-4
// the band's vertex and index ranges.
Status createBandSets(Device& device, const ExpandPipeline& pipeline, GpuMcgim* m) {
  const uint32_t band_count = uint32_t(m->bands.size());
  const uint32_t set_count = band_count + (m->compacted ? 1 : 0);
  VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 3 * band_count},
                                   {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2 * band_count + 5}};
  VkDescriptorPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pool_info.maxSets = set_count;
  pool_info.poolSizeCount = 2;
  pool_info.pPoolSizes = sizes;
  VK_CHECK(vkCreateDescriptorPool(device.device, &pool_info, nullptr, &m->pool));
  std::vector<VkDescriptorSetLayout> layouts(band_count, pipeline.set_layout);
  VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  alloc.descriptorPool = m->pool;
  alloc.descriptorSetCount = band_count;
  alloc.pSetLayouts = layouts.data();
  m->sets.resize(band_count);
  VK_CHECK(vkAllocateDescriptorSets(device.device, &alloc, m->sets.data()));
  for (uint32_t b = 0; b < band_count; ++b) {
    const ExpandBand& band = m->bands[b];
    VkDescriptorImageInfo images[3] = {{VK_NULL_HANDLE, m->positions.view, VK_IMAGE_LAYOUT_GENERAL},
                                       {VK_NULL_HANDLE, m->charts.view, VK_IMAGE_LAYOUT_GENERAL},
                                       {VK_NULL_HANDLE, m->flags.view, VK_IMAGE_LAYOUT_GENERAL}};
    VkDescriptorBufferInfo buffers[2] = {{m->vertices.buffer, band.vertex_offset, band.vertex_range},
                                         {m->indices.buffer, band.index_offset, band.index_range}};
    VkWriteDescriptorSet writes[5]{};
    for (uint32_t i = 0; i < 5; ++i) {
      writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[i].dstSet = m->sets[b];
      writes[i].dstBinding = i;
      writes[i].descriptorCount = 1;
      writes[i].descriptorType = i < 3 ? VK_DESCRIPTOR_TYPE_STORAGE_IMAGE : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      if (i < 3)
        writes[i].pImageInfo = &images[i];
      else
        writes[i].pBufferInfo = &buffers[i - 3];
    }
    vkUpdateDescriptorSets(device.device, 5, writes, 0, nullptr);
  }
  return okStatus();
}

// m->compact_set from m->pool: the fixed indices, chunk counts, chunk offsets, compacted indices, indirect.
Status createCompactSet(Device& device, const ExpandPipeline& pipeline, GpuMcgim* m) {
  VkDescriptorSetAllocateInfo compact_alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  compact_alloc.descriptorPool = m->pool;
  compact_alloc.descriptorSetCount = 1;
  compact_alloc.pSetLayouts = &pipeline.compact_set_layout;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &compact_alloc, &m->compact_set));
  VkDescriptorBufferInfo buffers[5] = {{m->indices.buffer, 0, VK_WHOLE_SIZE},
                                       {m->chunk_counts.buffer, 0, VK_WHOLE_SIZE},
                                       {m->chunk_offsets.buffer, 0, VK_WHOLE_SIZE},
                                       {m->compact_indices.buffer, 0, VK_WHOLE_SIZE},
                                       {m->indirect.buffer, 0, VK_WHOLE_SIZE}};
  VkWriteDescriptorSet writes[5]{};
  for (uint32_t i = 0; i < 5; ++i) {
    writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[i].dstSet = m->compact_set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &buffers[i];
  }
  vkUpdateDescriptorSets(device.device, 5, writes, 0, nullptr);
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<GpuMcgim>> uploadMcgim(Device& device, const ExpandPipeline& pipeline,
                                              const GeometryImage& image, const UploadOptions& options) {
  if (Status st = checkUploadable(device, image); !st) return st.error();
  std::vector<uint32_t> flags = options.flags;
  if (flags.empty()) flags = seamFlags(image);
  if (flags.size() != image.size()) return makeError(ErrorCode::Internal, "uploadMcgim: flags do not match the image");

  auto m = std::make_unique<GpuMcgim>();
  m->device = device.device;
  const VkDeviceSize range = storageRange(device, options);
  if (Status st = planGpuMcgim(device, image, range, m.get()); !st) return st.error();
  if (options.quantized_positions && image.quantization && image.quantization->bits <= 16 && pipeline.pipeline_q16)
    m->quantization = image.quantization;
  if (Status st = createInputImages(device, m.get()); !st) return st.error();
  if (Status st = uploadInputs(device, image, flags, m.get()); !st) return st.error();
  if (Status st = createOutputBuffers(device, m.get()); !st) return st.error();
  if (Status st = createCompactBuffers(device, options.compact, range, m.get()); !st) return st.error();
  if (Status st = createBandSets(device, pipeline, m.get()); !st) return st.error();
  if (m->compacted)
    if (Status st = createCompactSet(device, pipeline, m.get()); !st) return st.error();
  return m;
}

void recordExpandFixed(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim) {
  const bool q16 = mcgim.quantization.has_value();
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, q16 ? pipeline.pipeline_q16 : pipeline.pipeline);
  gpu::vec4 quantization{0, 0, 0, 0};
  if (q16)
    quantization = {mcgim.quantization->origin[0], mcgim.quantization->origin[1], mcgim.quantization->origin[2],
                    mcgim.quantization->step};
  for (size_t b = 0; b < mcgim.bands.size(); ++b) {
    const ExpandBand& band = mcgim.bands[b];
    gpu::ExpandParams params{
        mcgim.width, mcgim.height, band.row_begin, band.row_end, band.vertex_base, band.index_base, 0, 0, quantization};
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout, 0, 1, &mcgim.sets[b], 0, nullptr);
    vkCmdPushConstants(cmd, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    uint32_t rows = band.row_end - band.row_begin;
    vkCmdDispatch(cmd, (mcgim.width + MCGIM_EXPAND_GROUP_X - 1) / MCGIM_EXPAND_GROUP_X,
                  (rows + MCGIM_EXPAND_GROUP_Y - 1) / MCGIM_EXPAND_GROUP_Y, 1);
  }
  computeBarrier(
      cmd,
      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_INDEX_READ_BIT |
          VK_ACCESS_TRANSFER_READ_BIT,
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
}

void recordCompact(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim) {
  if (!mcgim.compacted) return;
  gpu::CompactParams params{mcgim.quad_count, mcgim.chunk_count, 0, 0};
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.compact_layout, 0, 1, &mcgim.compact_set, 0,
                          nullptr);
  vkCmdPushConstants(cmd, pipeline.compact_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
  const VkAccessFlags rw = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.compact_count);
  vkCmdDispatch(cmd, mcgim.chunk_count, 1, 1);
  computeBarrier(cmd, rw, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.compact_scan);
  vkCmdDispatch(cmd, 1, 1, 1);
  computeBarrier(cmd, rw, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.compact_scatter);
  vkCmdDispatch(cmd, mcgim.chunk_count, 1, 1);
  computeBarrier(
      cmd, VK_ACCESS_INDEX_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT,
      VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
}

void recordExpand(VkCommandBuffer cmd, const ExpandPipeline& pipeline, const GpuMcgim& mcgim) {
  VkMemoryBarrier before{VK_STRUCTURE_TYPE_MEMORY_BARRIER};  // earlier reads of the outputs (draws, copies)
  before.srcAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  before.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &before, 0,
                       nullptr, 0, nullptr);
  recordExpandFixed(cmd, pipeline, mcgim);
  recordCompact(cmd, pipeline, mcgim);
}

Status expand(Device& device, const ExpandPipeline& pipeline, GpuMcgim& mcgim) {
  return submitAndWait(device, [&](VkCommandBuffer cmd) { recordExpand(cmd, pipeline, mcgim); });
}

Result<ExpandedMcgim> readExpanded(Device& device, const GpuMcgim& mcgim) {
  ExpandedMcgim out;
  out.vertices.resize(mcgim.vertex_count);
  out.indices.resize(mcgim.index_count);
  Status st = readBuffer(device, mcgim.vertices, out.vertices.data(), out.vertices.size() * sizeof(gpu::GpuVertex));
  if (!st) return st.error();
  if (!out.indices.empty()) {
    st = readBuffer(device, mcgim.indices, out.indices.data(), out.indices.size() * sizeof(uint32_t));
    if (!st) return st.error();
  }
  if (mcgim.compacted) {
    st = readBuffer(device, mcgim.indirect, &out.indirect, sizeof(out.indirect));
    if (!st) return st.error();
    if (out.indirect.index_count > mcgim.index_count)
      return makeError(ErrorCode::Internal, "compaction produced more indices than the fixed layout");
    out.compact_indices.resize(out.indirect.index_count);
    if (!out.compact_indices.empty()) {
      st = readBuffer(device, mcgim.compact_indices, out.compact_indices.data(),
                      out.compact_indices.size() * sizeof(uint32_t));
      if (!st) return st.error();
    }
  }
  return out;
}

}  // namespace mcgim
