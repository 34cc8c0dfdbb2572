#include "gpu_texture.h"

#include <cstring>
#include <map>

namespace mcgim {

GpuTexture::~GpuTexture() {
  if (!device) return;
  if (pool) vkDestroyDescriptorPool(device, pool, nullptr);  // frees `set`
  if (sampler) vkDestroySampler(device, sampler, nullptr);
}

namespace {

// The bytes of the whole chain; ErrorCode::BadInput for an empty chain, a side over maxImageDimension2D or a
// level that is not max(1, size/2) of the previous one.
Result<VkDeviceSize> checkMipChain(const Device& device, const std::vector<RgbaImage>& levels) {
  if (levels.empty() || levels[0].width < 1 || levels[0].height < 1)
    return makeError(ErrorCode::BadInput, "texture has no pixels");
  const uint32_t max_dim = device.properties.limits.maxImageDimension2D;
  if (uint32_t(levels[0].width) > max_dim || uint32_t(levels[0].height) > max_dim)
    return makeError(ErrorCode::BadInput, "texture " + std::to_string(levels[0].width) + "x" +
                                              std::to_string(levels[0].height) + " exceeds the device's " +
                                              std::to_string(max_dim) + " texels a side");
  VkDeviceSize bytes = 0;
  for (size_t l = 0; l < levels.size(); ++l) {
    int w = l ? std::max(1, levels[l - 1].width / 2) : levels[0].width;
    int h = l ? std::max(1, levels[l - 1].height / 2) : levels[0].height;
    if (levels[l].width != w || levels[l].height != h || levels[l].rgba.size() != levels[l].size() * 4)
      return makeError(ErrorCode::BadInput, "texture mip level " + std::to_string(l) + " has the wrong size");
    bytes += levels[l].rgba.size();
  }
  return bytes;
}

// t->image: R8G8B8A8_UNORM, width×height, t->levels mip levels, device-local memory, a view of every level.
Status createTextureImage(Device& device, uint32_t width, uint32_t height, GpuTexture* t) {
  Image& im = t->image;
  im.device = device.device;
  im.format = VK_FORMAT_R8G8B8A8_UNORM;
  im.width = width;
  im.height = height;
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = im.format;
  info.extent = {im.width, im.height, 1};
  info.mipLevels = t->levels;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_SAMPLED_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VK_CHECK(vkCreateImage(device.device, &info, nullptr, &im.image));
  VkMemoryRequirements req{};
  vkGetImageMemoryRequirements(device.device, im.image, &req);
  int type = findMemoryType(device.memory, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (type < 0) type = findMemoryType(device.memory, req.memoryTypeBits, 0);
  if (type < 0) return makeError(ErrorCode::Vulkan, "no memory type for a texture");
  VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = uint32_t(type);
  VK_CHECK(vkAllocateMemory(device.device, &alloc, nullptr, &im.memory));
  VK_CHECK(vkBindImageMemory(device.device, im.image, im.memory, 0));
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = im.image;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = im.format;
  view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, t->levels, 0, 1};
  VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &im.view));
  return okStatus();
}

// Copies every level into `staging` (mapped, `levels` bytes back to back) and returns one copy region a level.
std::vector<VkBufferImageCopy> stageLevels(const std::vector<RgbaImage>& levels, Buffer& staging) {
  std::vector<VkBufferImageCopy> regions;
  VkDeviceSize offset = 0;
  for (size_t l = 0; l < levels.size(); ++l) {
    std::memcpy(static_cast<uint8_t*>(staging.mapped) + offset, levels[l].rgba.data(), levels[l].rgba.size());
    VkBufferImageCopy r{};
    r.bufferOffset = offset;
    r.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, uint32_t(l), 0, 1};
    r.imageExtent = {uint32_t(levels[l].width), uint32_t(levels[l].height), 1};
    regions.push_back(r);
    offset += levels[l].rgba.size();
  }
  return regions;
}

// Copies `regions` of `staging` into `im` and leaves its `levels` levels SHADER_READ_ONLY_OPTIMAL; waits.
Status copyLevels(Device& device, const Buffer& staging, const std::vector<VkBufferImageCopy>& regions, const Image& im,
                  uint32_t levels) {
  return submitAndWait(device, [&](VkCommandBuffer cmd) {
    VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.image = im.image;
    barrier.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, levels, 0, 1};
    barrier.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    barrier.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    barrier.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0,
                         nullptr, 1, &barrier);
    vkCmdCopyBufferToImage(cmd, staging.buffer, im.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           uint32_t(regions.size()), regions.data());
    barrier.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    barrier.newLayout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, 0, 0, nullptr, 0,
                         nullptr, 1, &barrier);
  });
}

// t->sampler for `address` and `filter` (and t->max_anisotropy), t->pool and t->set, bound to t->image.
Status createTextureSet(Device& device, const RenderPipelines& pipelines, TextureAddress address, TextureFilter filter,
                        GpuTexture* t) {
  VkSamplerCreateInfo s{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  const bool linear = filter != TextureFilter::Nearest;
  t->max_anisotropy = filter == TextureFilter::Anisotropic ? kMaxTextureAnisotropy : 1;
  s.magFilter = s.minFilter = linear ? VK_FILTER_LINEAR : VK_FILTER_NEAREST;
  s.mipmapMode = linear ? VK_SAMPLER_MIPMAP_MODE_LINEAR : VK_SAMPLER_MIPMAP_MODE_NEAREST;
  s.addressModeU = s.addressModeV = s.addressModeW =
      address == TextureAddress::Repeat ? VK_SAMPLER_ADDRESS_MODE_REPEAT : VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  s.minLod = 0;
  s.maxLod = float(t->levels);
  VK_CHECK(vkCreateSampler(device.device, &s, nullptr, &t->sampler));
  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1};
  VkDescriptorPoolCreateInfo pool{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pool.maxSets = 1;
  pool.poolSizeCount = 1;
  pool.pPoolSizes = &size;
  VK_CHECK(vkCreateDescriptorPool(device.device, &pool, nullptr, &t->pool));
  VkDescriptorSetAllocateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  set.descriptorPool = t->pool;
  set.descriptorSetCount = 1;
  set.pSetLayouts = &pipelines.texture_set_layout;
  VK_CHECK(vkAllocateDescriptorSets(device.device, &set, &t->set));
  VkDescriptorImageInfo image_info{t->sampler, t->image.view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  VkWriteDescriptorSet write{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  write.dstSet = t->set;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  write.pImageInfo = &image_info;
  vkUpdateDescriptorSets(device.device, 1, &write, 0, nullptr);
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<GpuTexture>> uploadTexture(Device& device, const RenderPipelines& pipelines,
                                                  const std::vector<RgbaImage>& levels, TextureAddress address,
                                                  TextureFilter filter) {
  Result<VkDeviceSize> bytes = checkMipChain(device, levels);
  if (!bytes) return bytes.error();
  auto t = std::make_unique<GpuTexture>();
  t->device = device.device;
  t->levels = uint32_t(levels.size());
  if (Status st = createTextureImage(device, uint32_t(levels[0].width), uint32_t(levels[0].height), t.get()); !st)
    return st.error();
  Result<Buffer> staging = createBuffer(device, *bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload);
  if (!staging) return staging.error();
  const std::vector<VkBufferImageCopy> regions = stageLevels(levels, *staging);
  if (Status st = copyLevels(device, *staging, regions, t->image, t->levels); !st) return st.error();
  if (Status st = createTextureSet(device, pipelines, address, filter, t.get()); !st) return st.error();
  return t;
}

Result<std::unique_ptr<GpuTexturedMesh>> uploadTexturedMesh(Device& device, const Mesh& mesh) {
  if (mesh.faces.empty()) return makeError(ErrorCode::BadInput, mesh.source + ": no triangles to draw");
  if (mesh.corner_uvs.size() != mesh.faces.size() * 3)
    return makeError(ErrorCode::BadInput, mesh.source + ": no texture coordinates to draw with");
  const std::vector<Vec3> normals = vertexNormals(mesh);
  // One vertex per distinct (vertex, uv bits), numbered in corner order.
  std::map<std::tuple<uint32_t, double, double>, uint32_t> ids;
  std::vector<gpu::GpuVertex> vertices;
  std::vector<float> uvs;
  std::vector<uint32_t> indices;
  auto m = std::make_unique<GpuTexturedMesh>();
  for (size_t c = 0; c < mesh.corner_uvs.size(); ++c) {
    uint32_t v = mesh.faces[c / 3][c % 3];
    Vec2 uv = mesh.corner_uvs[c];
    auto [it, inserted] = ids.try_emplace({v, uv.x, uv.y}, uint32_t(vertices.size()));
    if (inserted) {
      const Vec3 &p = mesh.positions[v], &n = normals[v];
      vertices.push_back({{float(p.x), float(p.y), float(p.z)}, 0u, {float(n.x), float(n.y), float(n.z)}, 0u});
      uvs.push_back(float(uv.x));
      uvs.push_back(float(uv.y));
      m->bounds.add(p);
    }
    indices.push_back(it->second);
  }
  const VkBufferUsageFlags dst = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  auto vb = createBuffer(device, vertices.size() * sizeof(gpu::GpuVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst,
                         MemoryUse::Device);
  if (!vb) return vb.error();
  m->vertices = std::move(*vb);
  auto ub =
      createBuffer(device, uvs.size() * sizeof(float), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | dst, MemoryUse::Device);
  if (!ub) return ub.error();
  m->uvs = std::move(*ub);
  auto ib = createBuffer(device, indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT | dst,
                         MemoryUse::Device);
  if (!ib) return ib.error();
  m->indices = std::move(*ib);
  if (auto s = uploadBuffer(device, m->vertices, vertices.data(), vertices.size() * sizeof(gpu::GpuVertex)); !s)
    return s.error();
  if (auto s = uploadBuffer(device, m->uvs, uvs.data(), uvs.size() * sizeof(float)); !s) return s.error();
  if (auto s = uploadBuffer(device, m->indices, indices.data(), indices.size() * sizeof(uint32_t)); !s)
    return s.error();
  m->vertex_count = uint32_t(vertices.size());
  m->index_count = uint32_t(indices.size());
  return m;
}

DrawInput texturedDrawInput(const GpuMcgim& mcgim, const GpuTexture& texture, int scale, bool fixed_layout) {
  DrawInput in = drawInput(mcgim, fixed_layout);
  in.texture = texture.set;
  in.max_anisotropy = texture.max_anisotropy;
  in.grid_width = mcgim.width;
  TextureMapping map = mcgimTextureMapping(scale, int(texture.image.width), int(texture.image.height));
  in.uv_scale[0] = map.scale[0];
  in.uv_scale[1] = map.scale[1];
  in.uv_offset[0] = map.offset[0];
  in.uv_offset[1] = map.offset[1];
  return in;
}

DrawInput texturedDrawInput(const GpuTexturedMesh& mesh, const GpuTexture& texture) {
  DrawInput in{mesh.vertices.buffer, mesh.indices.buffer, mesh.index_count, 1, VK_NULL_HANDLE};
  in.texture = texture.set;
  in.max_anisotropy = texture.max_anisotropy;
  in.uvs = mesh.uvs.buffer;
  return in;
}

}  // namespace mcgim
