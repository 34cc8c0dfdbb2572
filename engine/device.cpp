#include "device.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace mcgim {

const char* vkResultName(VkResult result) {
  switch (result) {
#define MCGIM_VK_NAME(r) \
  case r:                \
    return #r;
    MCGIM_VK_NAME(VK_SUCCESS)
    MCGIM_VK_NAME(VK_NOT_READY)
    MCGIM_VK_NAME(VK_TIMEOUT)
    MCGIM_VK_NAME(VK_INCOMPLETE)
    MCGIM_VK_NAME(VK_ERROR_OUT_OF_HOST_MEMORY)
    MCGIM_VK_NAME(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    MCGIM_VK_NAME(VK_ERROR_INITIALIZATION_FAILED)
    MCGIM_VK_NAME(VK_ERROR_DEVICE_LOST)
    MCGIM_VK_NAME(VK_ERROR_MEMORY_MAP_FAILED)
    MCGIM_VK_NAME(VK_ERROR_LAYER_NOT_PRESENT)
    MCGIM_VK_NAME(VK_ERROR_EXTENSION_NOT_PRESENT)
    MCGIM_VK_NAME(VK_ERROR_FEATURE_NOT_PRESENT)
    MCGIM_VK_NAME(VK_ERROR_INCOMPATIBLE_DRIVER)
    MCGIM_VK_NAME(VK_ERROR_TOO_MANY_OBJECTS)
    MCGIM_VK_NAME(VK_ERROR_FORMAT_NOT_SUPPORTED)
    MCGIM_VK_NAME(VK_ERROR_FRAGMENTED_POOL)
    MCGIM_VK_NAME(VK_ERROR_OUT_OF_POOL_MEMORY)
    MCGIM_VK_NAME(VK_ERROR_UNKNOWN)
#undef MCGIM_VK_NAME
    default:
      return "VkResult(unknown)";
  }
}

Error vulkanError(std::string_view what, VkResult result) {
  return makeError(ErrorCode::Vulkan, std::string(what) + " failed: " + vkResultName(result));
}

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int typeRank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 3;
    default:
      return 4;
  }
}

std::string rejection(const DeviceCandidate& c) {
  if (VK_API_VERSION_MAJOR(c.api_version) < 1 ||
      (VK_API_VERSION_MAJOR(c.api_version) == 1 && VK_API_VERSION_MINOR(c.api_version) < 3))
    return "Vulkan " + std::to_string(VK_API_VERSION_MAJOR(c.api_version)) + "." +
           std::to_string(VK_API_VERSION_MINOR(c.api_version)) + " < 1.3";
  if (!c.has_graphics_compute_queue) return "no graphics+compute queue";
  if (!c.has_required_features) return "lacks dynamicRendering, fillModeNonSolid or RGBA32F/R32UI storage images";
  if (!c.can_present) return "cannot present to the window surface";
  return {};
}

VKAPI_ATTR VkBool32 VKAPI_CALL debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT, VkDebugUtilsMessageTypeFlagsEXT,
                                             const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  static_cast<Device*>(user)->recordMessage(data && data->pMessage ? data->pMessage : "(no message)");
  return VK_FALSE;
}

bool hasLayer(const char* name) {
  uint32_t count = 0;
  if (vkEnumerateInstanceLayerProperties(&count, nullptr) != VK_SUCCESS) return false;
  std::vector<VkLayerProperties> layers(count);
  if (vkEnumerateInstanceLayerProperties(&count, layers.data()) != VK_SUCCESS) return false;
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool storageFormat(VkPhysicalDevice physical, VkFormat format) {
  VkFormatProperties props{};
  vkGetPhysicalDeviceFormatProperties(physical, format, &props);
  return (props.optimalTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT) != 0;
}

int graphicsComputeFamily(VkPhysicalDevice physical) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
  for (uint32_t i = 0; i < count; ++i) {
    VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    if ((families[i].queueFlags & need) == need) return int(i);
  }
  return -1;
}

DeviceCandidate describe(VkPhysicalDevice physical, VkSurfaceKHR surface) {
  VkPhysicalDeviceProperties props{};
  vkGetPhysicalDeviceProperties(physical, &props);
  DeviceCandidate c;
  c.name = props.deviceName;
  c.type = props.deviceType;
  c.api_version = props.apiVersion;
  const int family = graphicsComputeFamily(physical);
  c.has_graphics_compute_queue = family >= 0;
  if (surface && family >= 0) {
    VkBool32 present = VK_FALSE;
    c.can_present = vkGetPhysicalDeviceSurfaceSupportKHR(physical, uint32_t(family), surface, &present) == VK_SUCCESS &&
                    present == VK_TRUE;
  }
  if (VK_API_VERSION_MINOR(props.apiVersion) >= 3 || VK_API_VERSION_MAJOR(props.apiVersion) > 1) {
    VkPhysicalDeviceVulkan13Features f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f13};
    vkGetPhysicalDeviceFeatures2(physical, &f2);
    c.has_required_features = f13.dynamicRendering && f2.features.fillModeNonSolid &&
                              storageFormat(physical, VK_FORMAT_R32G32B32A32_SFLOAT) &&
                              storageFormat(physical, VK_FORMAT_R32_UINT);
  }
  return c;
}

}  // namespace

Result<size_t> chooseDevice(const std::vector<DeviceCandidate>& candidates, std::string_view wanted) {
  std::string reasons;
  size_t best = candidates.size();
  std::string want = lower(wanted);
  for (size_t i = 0; i < candidates.size(); ++i) {
    const DeviceCandidate& c = candidates[i];
    std::string why = rejection(c);
    if (why.empty() && !want.empty() && lower(c.name).find(want) == std::string::npos) why = "name does not match";
    if (!why.empty()) {
      reasons += (reasons.empty() ? "" : "; ") + c.name + ": " + why;
      continue;
    }
    if (best == candidates.size() || typeRank(c.type) < typeRank(candidates[best].type)) best = i;
  }
  if (best < candidates.size()) return best;
  std::string head =
      want.empty() ? "no usable Vulkan device" : "no usable Vulkan device matches '" + std::string(wanted) + "'";
  if (candidates.empty()) return makeError(ErrorCode::Vulkan, head + " (no physical devices)");
  return makeError(ErrorCode::Vulkan, head + " (" + reasons + ")");
}

Device::~Device() {
  if (device) {
    bool idle = true;
    for (auto [fence, cmd] : abandoned) {
      if (vkWaitForFences(device, 1, &fence, VK_TRUE, fence_timeout_ns) == VK_TIMEOUT) {
        idle = false;
        continue;
      }
      vkDestroyFence(device, fence, nullptr);
      if (command_pool) vkFreeCommandBuffers(device, command_pool, 1, &cmd);
    }
    if (!idle) {
      std::fprintf(stderr, "mcgim: the GPU is still busy with work that timed out; not destroying the device\n");
      return;
    }
    vkDeviceWaitIdle(device);
    if (command_pool) vkDestroyCommandPool(device, command_pool, nullptr);
    vkDestroyDevice(device, nullptr);
  }
  if (surface) vkDestroySurfaceKHR(instance, surface, nullptr);
  if (messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance, messenger, nullptr);
  }
  if (instance) vkDestroyInstance(instance, nullptr);
}

void Device::markLost(std::string reason) {
  if (lost) return;
  lost = true;
  lost_reason = oneLine(std::move(reason));
}

std::vector<std::string> Device::messages() const {
  std::lock_guard lock(mutex_);
  return messages_;
}

void Device::recordMessage(std::string message) {
  if (print_messages) std::fprintf(stderr, "vulkan validation: %s\n", message.c_str());
  std::lock_guard lock(mutex_);
  messages_.push_back(std::move(message));
  ++message_count_;
}

namespace {

const char* const kValidation = "VK_LAYER_KHRONOS_validation";

// dev->fence_timeout_ns from MCGIM_GPU_TIMEOUT (seconds) when it is set; ErrorCode::BadUsage when it is not a
// number in (0, 1e6].
Status readFenceTimeout(Device* dev) {
  if (const char* env = std::getenv("MCGIM_GPU_TIMEOUT")) {
    char* end = nullptr;
    double seconds = std::strtod(env, &end);
    if (end == env || !(seconds > 0) || seconds > 1e6)
      return makeError(ErrorCode::BadUsage, "MCGIM_GPU_TIMEOUT='" + std::string(env) + "' is not a number of seconds");
    dev->fence_timeout_ns = uint64_t(seconds * 1e9);
  }
  return okStatus();
}

// dev->instance (Vulkan 1.3, options.instance_extensions) and, with validation, the layer and dev->messenger,
// whose callback records warnings and errors in `dev` (instance creation included).
Status createInstance(const DeviceOptions& options, Device* dev) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "mcgim";
  app.apiVersion = VK_API_VERSION_1_3;
  std::vector<const char*> layers, extensions;
  for (const std::string& e : options.instance_extensions) extensions.push_back(e.c_str());
  if (options.validation) {
    layers.push_back(kValidation);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkDebugUtilsMessengerCreateInfoEXT messenger_info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  messenger_info.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messenger_info.pfnUserCallback = debugCallback;
  messenger_info.pUserData = dev;

  VkInstanceCreateInfo instance_info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  instance_info.pApplicationInfo = &app;
  instance_info.enabledLayerCount = uint32_t(layers.size());
  instance_info.ppEnabledLayerNames = layers.data();
  instance_info.enabledExtensionCount = uint32_t(extensions.size());
  instance_info.ppEnabledExtensionNames = extensions.data();
  if (options.validation) instance_info.pNext = &messenger_info;  // also covers instance creation
  VK_CHECK(vkCreateInstance(&instance_info, nullptr, &dev->instance));
  if (options.validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(dev->instance, "vkCreateDebugUtilsMessengerEXT"));
    if (!create) return makeError(ErrorCode::Vulkan, "vkCreateDebugUtilsMessengerEXT is not available");
    VK_CHECK(create(dev->instance, &messenger_info, nullptr, &dev->messenger));
  }
  return okStatus();
}

// dev->surface (options.make_surface) and dev->physical by chooseDevice (options.name, else MCGIM_DEVICE),
// with its queue family, properties and memory properties.
Status choosePhysicalDevice(const DeviceOptions& options, Device* dev) {
  uint32_t count = 0;
  VK_CHECK(vkEnumeratePhysicalDevices(dev->instance, &count, nullptr));
  std::vector<VkPhysicalDevice> physicals(count);
  VK_CHECK(vkEnumeratePhysicalDevices(dev->instance, &count, physicals.data()));
  if (options.make_surface) {
    dev->surface = options.make_surface(dev->instance);
    if (!dev->surface) return makeError(ErrorCode::Vulkan, "could not create the window surface");
  }
  std::vector<DeviceCandidate> candidates;
  for (VkPhysicalDevice p : physicals) candidates.push_back(describe(p, dev->surface));
  std::string wanted = options.name;
  if (wanted.empty()) {
    if (const char* env = std::getenv("MCGIM_DEVICE")) wanted = env;
  }
  Result<size_t> chosen = chooseDevice(candidates, wanted);
  if (!chosen) return chosen.error();
  dev->physical = physicals[*chosen];
  dev->queue_family = uint32_t(graphicsComputeFamily(dev->physical));
  vkGetPhysicalDeviceProperties(dev->physical, &dev->properties);
  vkGetPhysicalDeviceMemoryProperties(dev->physical, &dev->memory);
  return okStatus();
}

// dev->device with one queue (dev->queue), dynamicRendering, fillModeNonSolid, shaderStorageImageExtendedFormats
// where RGBA16UI storage images work (dev->storage_rgba16ui), multiDrawIndirect + drawIndirectFirstInstance and
// drawIndirectCount where supported (dev->multi_draw_indirect, dev->draw_indirect_count), and VK_KHR_swapchain with a
// surface.
Status createLogicalDevice(Device* dev) {
  float priority = 1.0f;
  VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue_info.queueFamilyIndex = dev->queue_family;
  queue_info.queueCount = 1;
  queue_info.pQueuePriorities = &priority;
  VkPhysicalDeviceVulkan12Features supported12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceFeatures2 supported2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &supported12};
  vkGetPhysicalDeviceFeatures2(dev->physical, &supported2);
  const VkPhysicalDeviceFeatures& supported = supported2.features;
  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  dev->draw_indirect_count = supported12.drawIndirectCount;
  f12.drawIndirectCount = supported12.drawIndirectCount;
  VkPhysicalDeviceVulkan13Features f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES, &f12};
  f13.dynamicRendering = VK_TRUE;
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f13};
  features.features.fillModeNonSolid = VK_TRUE;
  dev->multi_draw_indirect = supported.multiDrawIndirect && supported.drawIndirectFirstInstance;
  features.features.multiDrawIndirect = supported.multiDrawIndirect;
  features.features.drawIndirectFirstInstance = supported.drawIndirectFirstInstance;
  dev->storage_rgba16ui =
      supported.shaderStorageImageExtendedFormats && storageFormat(dev->physical, VK_FORMAT_R16G16B16A16_UINT);
  features.features.shaderStorageImageExtendedFormats = dev->storage_rgba16ui ? VK_TRUE : VK_FALSE;
  VkDeviceCreateInfo device_info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &features};
  device_info.queueCreateInfoCount = 1;
  device_info.pQueueCreateInfos = &queue_info;
  const char* swapchain = VK_KHR_SWAPCHAIN_EXTENSION_NAME;
  if (dev->surface) {
    device_info.enabledExtensionCount = 1;
    device_info.ppEnabledExtensionNames = &swapchain;
  }
  VK_CHECK(vkCreateDevice(dev->physical, &device_info, nullptr, &dev->device));
  vkGetDeviceQueue(dev->device, dev->queue_family, 0, &dev->queue);
  return okStatus();
}

// dev->command_pool (resettable command buffers) of the queue's family.
Status createCommandPool(Device* dev) {
  VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool_info.queueFamilyIndex = dev->queue_family;
  VK_CHECK(vkCreateCommandPool(dev->device, &pool_info, nullptr, &dev->command_pool));
  return okStatus();
}

}  // namespace

Result<std::unique_ptr<Device>> createDevice(const DeviceOptions& options) {
  auto dev = std::make_unique<Device>();
  dev->print_messages = options.print_messages;
  if (Status st = readFenceTimeout(dev.get()); !st) return st.error();
  if (options.validation && !hasLayer(kValidation))
    return makeError(ErrorCode::Vulkan, "validation requested but VK_LAYER_KHRONOS_validation is not installed");
  if (Status st = createInstance(options, dev.get()); !st) return st.error();
  if (Status st = choosePhysicalDevice(options, dev.get()); !st) return st.error();
  if (Status st = createLogicalDevice(dev.get()); !st) return st.error();
  if (Status st = createCommandPool(dev.get()); !st) return st.error();
  return dev;
}

Status submitAndWait(Device& device, const std::function<void(VkCommandBuffer)>& record) {
  if (device.lost) return makeError(ErrorCode::Vulkan, "the Vulkan device was lost: " + device.lost_reason);
  VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  alloc.commandPool = device.command_pool;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateCommandBuffers(device.device, &alloc, &cmd));
  VkFence fence = VK_NULL_HANDLE;
  // Frees the command buffer and fence unless the GPU may still use them (then Device::abandoned owns them).
  struct Release {
    Device& d;
    VkCommandBuffer c;
    VkFence& f;
    bool keep = false;
    ~Release() {
      if (keep) {
        d.abandoned.push_back({f, c});
        return;
      }
      if (f) vkDestroyFence(d.device, f, nullptr);
      vkFreeCommandBuffers(d.device, d.command_pool, 1, &c);
    }
  } release{device, cmd, fence};
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
  record(cmd);
  VK_CHECK(vkEndCommandBuffer(cmd));
  VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VK_CHECK(vkCreateFence(device.device, &fence_info, nullptr, &fence));
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd;
  VkResult r = std::exchange(device.inject_submit_failure, VK_SUCCESS);
  if (r == VK_SUCCESS) r = vkQueueSubmit(device.queue, 1, &submit, fence);
  if (r == VK_SUCCESS) r = vkWaitForFences(device.device, 1, &fence, VK_TRUE, device.fence_timeout_ns);
  if (r == VK_SUCCESS) return okStatus();
  if (r == VK_TIMEOUT) {
    release.keep = true;
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", double(device.fence_timeout_ns) * 1e-9);
    std::string why = std::string("GPU work did not finish within ") + seconds + " s (MCGIM_GPU_TIMEOUT)";
    device.markLost(why);
    return makeError(ErrorCode::Vulkan, why);
  }
  if (r == VK_ERROR_DEVICE_LOST) {
    device.markLost("VK_ERROR_DEVICE_LOST (driver reset or crash)");
    return makeError(ErrorCode::Vulkan, "the Vulkan device was lost: " + device.lost_reason);
  }
  return vulkanError("vkQueueSubmit/vkWaitForFences", r);
}

}  // namespace mcgim
