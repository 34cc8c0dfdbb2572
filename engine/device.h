// Vulkan instance and device set-up, headless (no surface needed): physical-device choice, validation layers
// with a debug messenger that counts every message, one graphics+compute queue, and a one-shot submit helper.
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common.h"

namespace mcgim {

// "vkCreateDevice failed: VK_ERROR_INITIALIZATION_FAILED" (ErrorCode::Vulkan).
Error vulkanError(std::string_view what, VkResult result);
const char* vkResultName(VkResult result);

// Returns the Error from the enclosing function (which returns Result<T> or Status) when `call` fails.
#define VK_CHECK(call)                                                                        \
  do {                                                                                        \
    VkResult vk_check_result_ = (call);                                                       \
    if (vk_check_result_ != VK_SUCCESS) return ::mcgim::vulkanError(#call, vk_check_result_); \
  } while (0)

// What device choice needs to know of one physical device (testable without a GPU).
struct DeviceCandidate {
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  bool has_graphics_compute_queue = false;
  bool has_required_features = false;  // dynamicRendering, fillModeNonSolid, storage-image formats
  bool can_present = true;             // its graphics+compute queue presents to DeviceOptions::make_surface's surface
};

// Index of the device to use: `wanted` non-empty picks the first whose name contains it (case-insensitive);
// otherwise the first usable discrete GPU, then integrated, then virtual, then CPU (lavapipe), then other.
// A device is usable with Vulkan >= 1.3, a graphics+compute queue and the required features. The Error
// (ErrorCode::Vulkan) lists every device with the reason it was rejected.
Result<size_t> chooseDevice(const std::vector<DeviceCandidate>& candidates, std::string_view wanted);

struct DeviceOptions {
  std::string name;            // substring of the device name; empty: MCGIM_DEVICE, else the ranking above
  bool validation = false;     // VK_LAYER_KHRONOS_validation + debug messenger (ErrorCode::Vulkan if missing)
  bool print_messages = true;  // print each validation message to stderr
  // For windows (the viewer): extra instance extensions (e.g. glfwGetRequiredInstanceExtensions), and a
  // function making the surface once the instance exists (e.g. glfwCreateWindowSurface). With a surface the
  // device must present to it from its graphics+compute queue, and VK_KHR_swapchain is enabled.
  std::vector<std::string> instance_extensions;
  std::function<VkSurfaceKHR(VkInstance)> make_surface;
};

// The instance, chosen device and its queue. Not copyable or movable (the messenger points at it).
class Device {
 public:
  Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  ~Device();

  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  VkCommandPool command_pool = VK_NULL_HANDLE;
  VkSurfaceKHR surface = VK_NULL_HANDLE;  // from DeviceOptions::make_surface, destroyed with the device
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  bool print_messages = true;
  // R16G16B16A16_UINT storage images (and shaderStorageImageExtendedFormats, enabled): quantized positions
  // upload as 16-bit codes (expand.h).
  bool storage_rgba16ui = false;
  // Scenes (engine/gpu_scene.h): several indirect draws a call with their own first instance (required), and
  // their count read from a buffer (vkCmdDrawIndexedIndirectCount; else zero-count draws fill the rest).
  bool multi_draw_indirect = false;
  bool draw_indirect_count = false;

  // GPU work never hangs the host. submitAndWait waits this long for its fence
  // (default 120 s; MCGIM_GPU_TIMEOUT=seconds overrides at createDevice), then gives up with an Error.
  uint64_t fence_timeout_ns = 120'000'000'000ull;
  // Set once the driver reports VK_ERROR_DEVICE_LOST or a submission outlives fence_timeout_ns; every later
  // submitAndWait then fails at once with `lost_reason` (ErrorCode::Vulkan).
  bool lost = false;
  std::string lost_reason;
  // Tests: the next submission (submitAndWait) or memory allocation (resources.h) fails with this result as
  // if the driver had returned it, and the field resets to VK_SUCCESS.
  VkResult inject_submit_failure = VK_SUCCESS;
  VkResult inject_allocation_failure = VK_SUCCESS;
  // Submissions that timed out: their fence and command buffer may still be in use. The destructor waits
  // for them (fence_timeout_ns each) and, should one still be pending, leaks the device rather than hang or
  // destroy objects the GPU uses.
  std::vector<std::pair<VkFence, VkCommandBuffer>> abandoned;
  void markLost(std::string reason);

  std::string name() const { return properties.deviceName; }
  // Validation messages (warning or error severity, any type) received so far.
  size_t messageCount() const { return message_count_.load(); }
  std::vector<std::string> messages() const;
  void recordMessage(std::string message);

 private:
  std::atomic<size_t> message_count_{0};
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

Result<std::unique_ptr<Device>> createDevice(const DeviceOptions& options = {});

// Records `record` into a fresh primary command buffer, submits it with a fence and waits for the fence at most
// device.fence_timeout_ns. Errors (ErrorCode::Vulkan): the device is lost ("the Vulkan device was lost: ..."),
// the work did not finish in time ("... did not finish within N s"; the device then counts as lost), or a
// Vulkan call failed.
Status submitAndWait(Device& device, const std::function<void(VkCommandBuffer)>& record);

}  // namespace mcgim
