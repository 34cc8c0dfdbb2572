// Buffers and images: creation with a memory type chosen from the device, staging upload and readback.
// Each resource owns its handles (move-only) and destroys them with the VkDevice it was made from.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <utility>

#include "device.h"

namespace mcgim {

enum class MemoryUse {
  Device,    // device-local, not mapped
  Upload,    // host-visible + coherent, mapped (staging, host writes)
  Readback,  // host-visible, mapped, cached when available (host reads)
};

struct Buffer {
  VkDevice device = VK_NULL_HANDLE;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // for Upload / Readback
  bool coherent = true;

  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  Buffer(Buffer&& o) noexcept { *this = std::move(o); }
  Buffer& operator=(Buffer&& o) noexcept;
  ~Buffer() { reset(); }
  void reset();
};

struct Image {
  VkDevice device = VK_NULL_HANDLE;
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  uint32_t width = 0, height = 0;
  uint32_t levels = 1;  // mip levels; `view` covers them all
  uint32_t samples = 1;

  Image() = default;
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;
  Image(Image&& o) noexcept { *this = std::move(o); }
  Image& operator=(Image&& o) noexcept;
  ~Image() { reset(); }
  void reset();
};

// Memory type index with all `required` flags among `type_bits`, or -1.
int findMemoryType(const VkPhysicalDeviceMemoryProperties& memory, uint32_t type_bits, VkMemoryPropertyFlags required);

// Errors (ErrorCode::Vulkan, one line with the byte count): size 0 or beyond maxBufferSize, more than the
// memory heap holds, an allocation the driver refuses ("cannot allocate N bytes of device memory:
// VK_ERROR_OUT_OF_DEVICE_MEMORY"), a lost device.
Result<Buffer> createBuffer(Device& device, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use);
// A 2D image with `mip_levels` mip levels and one layer, layout UNDEFINED, and a colour or depth view of every
// level (`samples` > 1: a multisampled attachment). Errors as createBuffer, and a side of 0 or beyond
// maxImageDimension2D.
Result<Image> createImage(Device& device, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage,
                          VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT, uint32_t mip_levels = 1);

// Copies `bytes` into `dst` (any memory) through a staging buffer when dst is not mapped.
Status uploadBuffer(Device& device, Buffer& dst, const void* data, size_t bytes);
// Fills `image` (tightly packed texels) and leaves it in `final_layout`.
Status uploadImage(Device& device, Image& image, const void* data, size_t bytes, VkImageLayout final_layout);
// Copies the first `bytes` of `src` to host memory.
Status readBuffer(Device& device, const Buffer& src, void* data, size_t bytes);

// A full-image layout transition (every mip level) for colour or depth images.
void transitionImage(VkCommandBuffer cmd, const Image& image, VkImageLayout from, VkImageLayout to,
                     VkPipelineStageFlags src_stage, VkAccessFlags src_access, VkPipelineStageFlags dst_stage,
                     VkAccessFlags dst_access);

}  // namespace mcgim
