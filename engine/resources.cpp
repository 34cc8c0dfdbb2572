#include "resources.h"

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

namespace mcgim {

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    reset();
    device = std::exchange(o.device, VK_NULL_HANDLE);
    buffer = std::exchange(o.buffer, VK_NULL_HANDLE);
    memory = std::exchange(o.memory, VK_NULL_HANDLE);
    size = std::exchange(o.size, 0);
    mapped = std::exchange(o.mapped, nullptr);
    coherent = o.coherent;
  }
  return *this;
}

void Buffer::reset() {
  if (device) {
    if (buffer) vkDestroyBuffer(device, buffer, nullptr);
    if (memory) vkFreeMemory(device, memory, nullptr);  // unmaps
  }
  device = VK_NULL_HANDLE;
  buffer = VK_NULL_HANDLE;
  memory = VK_NULL_HANDLE;
  mapped = nullptr;
  size = 0;
}

Image& Image::operator=(Image&& o) noexcept {
  if (this != &o) {
    reset();
    device = std::exchange(o.device, VK_NULL_HANDLE);
    image = std::exchange(o.image, VK_NULL_HANDLE);
    memory = std::exchange(o.memory, VK_NULL_HANDLE);
    view = std::exchange(o.view, VK_NULL_HANDLE);
    format = o.format;
    width = o.width;
    height = o.height;
    levels = o.levels;
    samples = o.samples;
  }
  return *this;
}

void Image::reset() {
  if (device) {
    if (view) vkDestroyImageView(device, view, nullptr);
    if (image) vkDestroyImage(device, image, nullptr);
    if (memory) vkFreeMemory(device, memory, nullptr);
  }
  device = VK_NULL_HANDLE;
  image = VK_NULL_HANDLE;
  memory = VK_NULL_HANDLE;
  view = VK_NULL_HANDLE;
}

int findMemoryType(const VkPhysicalDeviceMemoryProperties& memory, uint32_t type_bits, VkMemoryPropertyFlags required) {
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & required) == required) return int(i);
  return -1;
}

namespace {

bool isDepth(VkFormat f) {
  return f == VK_FORMAT_D32_SFLOAT || f == VK_FORMAT_D16_UNORM || f == VK_FORMAT_D24_UNORM_S8_UINT ||
         f == VK_FORMAT_D32_SFLOAT_S8_UINT;
}

Result<VkDeviceMemory> allocate(Device& device, const VkMemoryRequirements& req, MemoryUse use, bool* coherent) {
  int type = -1;
  *coherent = true;
  const VkMemoryPropertyFlags visible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  const VkMemoryPropertyFlags coherent_bit = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  switch (use) {
    case MemoryUse::Device:
      type = findMemoryType(device.memory, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
      if (type < 0) type = findMemoryType(device.memory, req.memoryTypeBits, 0);
      break;
    case MemoryUse::Upload:
      type = findMemoryType(device.memory, req.memoryTypeBits, visible | coherent_bit);
      break;
    case MemoryUse::Readback:
      type = findMemoryType(device.memory, req.memoryTypeBits,
                            visible | coherent_bit | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
      if (type < 0) type = findMemoryType(device.memory, req.memoryTypeBits, visible | coherent_bit);
      if (type < 0) {
        type = findMemoryType(device.memory, req.memoryTypeBits, visible);
        *coherent = false;
      }
      break;
  }
  if (type < 0)
    return makeError(ErrorCode::Vulkan, "no memory type for a " + std::to_string(req.size) + "-byte allocation");
  const char* kind = use == MemoryUse::Device ? "device" : (use == MemoryUse::Upload ? "upload" : "readback");
  const VkDeviceSize heap = device.memory.memoryHeaps[device.memory.memoryTypes[type].heapIndex].size;
  if (req.size > heap)
    return makeError(ErrorCode::Vulkan, "cannot allocate " + std::to_string(req.size) + " bytes of " + kind +
                                            " memory: the heap holds " + std::to_string(heap) + " bytes");
  VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = req.size;
  info.memoryTypeIndex = uint32_t(type);
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkResult r = std::exchange(device.inject_allocation_failure, VK_SUCCESS);
  if (r == VK_SUCCESS) r = vkAllocateMemory(device.device, &info, nullptr, &memory);
  if (r == VK_ERROR_DEVICE_LOST) device.markLost("VK_ERROR_DEVICE_LOST in vkAllocateMemory");
  if (r != VK_SUCCESS)
    return makeError(ErrorCode::Vulkan, "cannot allocate " + std::to_string(req.size) + " bytes of " + kind +
                                            " memory: " + vkResultName(r));
  return memory;
}

}  // namespace

Result<Buffer> createBuffer(Device& device, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use) {
  if (size == 0) return makeError(ErrorCode::Vulkan, "a buffer of 0 bytes was requested");
  if (device.lost) return makeError(ErrorCode::Vulkan, "the Vulkan device was lost: " + device.lost_reason);
  VkPhysicalDeviceMaintenance4Properties m4{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_4_PROPERTIES};
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &m4};
  vkGetPhysicalDeviceProperties2(device.physical, &props);
  if (m4.maxBufferSize > 0 && size > m4.maxBufferSize)
    return makeError(ErrorCode::Vulkan, "a buffer of " + std::to_string(size) +
                                            " bytes exceeds the device's largest (" + std::to_string(m4.maxBufferSize) +
                                            " bytes)");
  Buffer b;
  b.device = device.device;
  b.size = size;
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VK_CHECK(vkCreateBuffer(device.device, &info, nullptr, &b.buffer));
  VkMemoryRequirements req{};
  vkGetBufferMemoryRequirements(device.device, b.buffer, &req);
  Result<VkDeviceMemory> memory = allocate(device, req, use, &b.coherent);
  if (!memory)
    return makeError(ErrorCode::Vulkan, "buffer of " + std::to_string(size) + " bytes: " + memory.error().message);
  b.memory = *memory;
  VK_CHECK(vkBindBufferMemory(device.device, b.buffer, b.memory, 0));
  if (use != MemoryUse::Device) VK_CHECK(vkMapMemory(device.device, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped));
  return b;
}

Result<Image> createImage(Device& device, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage,
                          VkSampleCountFlagBits samples, uint32_t mip_levels) {
  const uint32_t max_side = device.properties.limits.maxImageDimension2D;
  if (width == 0 || height == 0 || width > max_side || height > max_side)
    return makeError(ErrorCode::Vulkan, "an image of " + std::to_string(width) + "x" + std::to_string(height) +
                                            " is outside the device's 1.." + std::to_string(max_side) + " per side");
  if (device.lost) return makeError(ErrorCode::Vulkan, "the Vulkan device was lost: " + device.lost_reason);
  Image im;
  im.device = device.device;
  im.format = format;
  im.width = width;
  im.height = height;
  im.levels = std::max(1u, mip_levels);
  im.samples = uint32_t(samples);
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = im.levels;
  info.arrayLayers = 1;
  info.samples = samples;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VK_CHECK(vkCreateImage(device.device, &info, nullptr, &im.image));
  VkMemoryRequirements req{};
  vkGetImageMemoryRequirements(device.device, im.image, &req);
  bool coherent = true;
  Result<VkDeviceMemory> memory = allocate(device, req, MemoryUse::Device, &coherent);
  if (!memory) return memory.error();
  im.memory = *memory;
  VK_CHECK(vkBindImageMemory(device.device, im.image, im.memory, 0));
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = im.image;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = format;
  view.subresourceRange = {VkImageAspectFlags(isDepth(format) ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT),
                           0, im.levels, 0, 1};
  VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &im.view));
  return im;
}

void transitionImage(VkCommandBuffer cmd, const Image& image, VkImageLayout from, VkImageLayout to,
                     VkPipelineStageFlags src_stage, VkAccessFlags src_access, VkPipelineStageFlags dst_stage,
                     VkAccessFlags dst_access) {
  VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  barrier.srcAccessMask = src_access;
  barrier.dstAccessMask = dst_access;
  barrier.oldLayout = from;
  barrier.newLayout = to;
  barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.image = image.image;
  barrier.subresourceRange = {
      VkImageAspectFlags(isDepth(image.format) ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT), 0,
      image.levels, 0, 1};
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &barrier);
}

Status uploadBuffer(Device& device, Buffer& dst, const void* data, size_t bytes) {
  if (bytes > dst.size) return makeError(ErrorCode::Internal, "uploadBuffer: more bytes than the buffer holds");
  if (dst.mapped) {
    std::memcpy(dst.mapped, data, bytes);
    return okStatus();
  }
  Result<Buffer> staging = createBuffer(device, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload);
  if (!staging) return staging.error();
  std::memcpy(staging->mapped, data, bytes);
  return submitAndWait(device, [&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd, staging->buffer, dst.buffer, 1, &region);
  });
}

Status uploadImage(Device& device, Image& image, const void* data, size_t bytes, VkImageLayout final_layout) {
  Result<Buffer> staging = createBuffer(device, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload);
  if (!staging) return staging.error();
  std::memcpy(staging->mapped, data, bytes);
  return submitAndWait(device, [&](VkCommandBuffer cmd) {
    transitionImage(cmd, image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                    VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {image.width, image.height, 1};
    vkCmdCopyBufferToImage(cmd, staging->buffer, image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    transitionImage(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, final_layout, VK_PIPELINE_STAGE_TRANSFER_BIT,
                    VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                    VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT);
  });
}

Status readBuffer(Device& device, const Buffer& src, void* data, size_t bytes) {
  if (bytes > src.size) return makeError(ErrorCode::Internal, "readBuffer: more bytes than the buffer holds");
  Result<Buffer> staging = createBuffer(device, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback);
  if (!staging) return staging.error();
  Status copied = submitAndWait(device, [&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd, src.buffer, staging->buffer, 1, &region);
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &barrier, 0, nullptr, 0,
                         nullptr);
  });
  if (!copied) return copied;
  if (!staging->coherent) {
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = staging->memory;
    range.size = VK_WHOLE_SIZE;
    VK_CHECK(vkInvalidateMappedMemoryRanges(device.device, 1, &range));
  }
  std::memcpy(data, staging->mapped, bytes);
  return okStatus();
}

}  // namespace mcgim
