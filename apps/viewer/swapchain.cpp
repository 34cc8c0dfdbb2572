#include "swapchain.h"

#include <algorithm>

#include "renderer.h"

namespace mcgim::viewer {

VkPresentModeKHR choosePresentMode(const std::vector<VkPresentModeKHR>& available, bool vsync) {
  if (vsync) return VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR wanted : {VK_PRESENT_MODE_MAILBOX_KHR, VK_PRESENT_MODE_IMMEDIATE_KHR})
    if (std::find(available.begin(), available.end(), wanted) != available.end()) return wanted;
  return VK_PRESENT_MODE_FIFO_KHR;
}

VkSurfaceFormatKHR chooseSurfaceFormat(const std::vector<VkSurfaceFormatKHR>& available) {
  for (VkFormat wanted : {VK_FORMAT_B8G8R8A8_UNORM, VK_FORMAT_R8G8B8A8_UNORM})
    for (const VkSurfaceFormatKHR& f : available)
      if (f.format == wanted && f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR) return f;
  return available.empty() ? VkSurfaceFormatKHR{VK_FORMAT_B8G8R8A8_UNORM, VK_COLOR_SPACE_SRGB_NONLINEAR_KHR}
                           : available.front();
}

VkSampleCountFlagBits supportedSamples(const Device& device, int wanted) {
  const VkSampleCountFlags offered =
      device.properties.limits.framebufferColorSampleCounts & device.properties.limits.framebufferDepthSampleCounts;
  for (int n = 64; n > 1; n /= 2)
    if (n <= wanted && (offered & VkSampleCountFlags(n))) return VkSampleCountFlagBits(n);
  return VK_SAMPLE_COUNT_1_BIT;
}

Result<VkRenderPass> createViewerRenderPass(Device& device, VkFormat color_format, VkSampleCountFlagBits samples) {
  const bool msaa = samples != VK_SAMPLE_COUNT_1_BIT;
  VkAttachmentDescription attachments[3]{};
  attachments[0].format = color_format;
  attachments[0].samples = samples;
  attachments[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  attachments[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  attachments[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  attachments[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  attachments[0].finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  attachments[1] = attachments[0];
  attachments[1].format = kDepthFormat;
  attachments[1].storeOp = VK_ATTACHMENT_STORE_OP_STORE;  // a scene's depth pyramid reads it (occlusion)
  attachments[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  if (msaa) {
    attachments[2] = attachments[0];
    attachments[2].samples = VK_SAMPLE_COUNT_1_BIT;
    attachments[2].loadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    attachments[0].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    attachments[0].finalLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  }
  VkAttachmentReference color_ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkAttachmentReference depth_ref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkAttachmentReference resolve_ref{2, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &color_ref;
  subpass.pResolveAttachments = msaa ? &resolve_ref : nullptr;
  subpass.pDepthStencilAttachment = &depth_ref;
  // The image comes from vkAcquireNextImageKHR (its semaphore waited at COLOR_ATTACHMENT_OUTPUT); the depth
  // buffer and the multisampled colour are shared by consecutive frames.
  VkSubpassDependency dependency{};
  dependency.srcSubpass = VK_SUBPASS_EXTERNAL;
  dependency.dstSubpass = 0;
  dependency.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  dependency.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
  dependency.srcAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  dependency.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                             VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  VkRenderPassCreateInfo info{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  info.attachmentCount = msaa ? 3 : 2;
  info.pAttachments = attachments;
  info.subpassCount = 1;
  info.pSubpasses = &subpass;
  info.dependencyCount = 1;
  info.pDependencies = &dependency;
  VkRenderPass pass = VK_NULL_HANDLE;
  VK_CHECK(vkCreateRenderPass(device.device, &info, nullptr, &pass));
  return pass;
}

void Swapchain::destroyViews() {
  if (!device) return;
  for (VkFramebuffer f : framebuffers) vkDestroyFramebuffer(device, f, nullptr);
  for (VkImageView v : views) vkDestroyImageView(device, v, nullptr);
  for (VkSemaphore s : render_finished) vkDestroySemaphore(device, s, nullptr);
  framebuffers.clear();
  views.clear();
  render_finished.clear();
  images.clear();
  depth.reset();
  color.reset();
}

void Swapchain::destroy() {
  destroyViews();
  if (device && swapchain) vkDestroySwapchainKHR(device, swapchain, nullptr);
  swapchain = VK_NULL_HANDLE;
}

Result<VkSurfaceFormatKHR> surfaceFormat(Device& device) {
  uint32_t count = 0;
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(device.physical, device.surface, &count, nullptr));
  std::vector<VkSurfaceFormatKHR> formats(count);
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(device.physical, device.surface, &count, formats.data()));
  return chooseSurfaceFormat(formats);
}

namespace {

// What the surface offers: its capabilities and present modes.
Status querySurface(Device& device, VkSurfaceCapabilitiesKHR& caps, std::vector<VkPresentModeKHR>& modes) {
  VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(device.physical, device.surface, &caps));
  uint32_t mode_count = 0;
  VK_CHECK(vkGetPhysicalDeviceSurfacePresentModesKHR(device.physical, device.surface, &mode_count, nullptr));
  modes.resize(mode_count);
  VK_CHECK(vkGetPhysicalDeviceSurfacePresentModesKHR(device.physical, device.surface, &mode_count, modes.data()));
  return okStatus();
}

// The surface's current extent, or width×height clamped to its limits where the window lets the swapchain
// decide (currentExtent 0xFFFFFFFF).
VkExtent2D swapchainExtent(const VkSurfaceCapabilitiesKHR& caps, uint32_t width, uint32_t height) {
  VkExtent2D extent = caps.currentExtent;
  if (extent.width == 0xFFFFFFFFu) {
    extent.width = std::clamp(width, caps.minImageExtent.width, caps.maxImageExtent.width);
    extent.height = std::clamp(height, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  return extent;
}

// Replaces sc's views and VkSwapchainKHR by a new swapchain of `extent` (the old one retired as its
// oldSwapchain, then destroyed) and records its format, present mode, extent and image count.
Status replaceSwapchain(Device& device, const VkSurfaceFormatKHR& format, const VkSurfaceCapabilitiesKHR& caps,
                        const std::vector<VkPresentModeKHR>& modes, VkExtent2D extent, uint32_t image_count, bool vsync,
                        Swapchain& sc) {
  sc.destroyViews();
  sc.device = device.device;
  VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  info.surface = device.surface;
  info.minImageCount = image_count;
  info.imageFormat = format.format;
  info.imageColorSpace = format.colorSpace;
  info.imageExtent = extent;
  info.imageArrayLayers = 1;
  // TRANSFER_SRC: screenshots are read back from the presented image.
  info.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = (caps.supportedTransforms & VK_SURFACE_TRANSFORM_IDENTITY_BIT_KHR)
                          ? VK_SURFACE_TRANSFORM_IDENTITY_BIT_KHR
                          : caps.currentTransform;
  info.compositeAlpha = (caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR)
                            ? VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR
                            : VkCompositeAlphaFlagBitsKHR(caps.supportedCompositeAlpha & -caps.supportedCompositeAlpha);
  info.presentMode = choosePresentMode(modes, vsync);
  info.clipped = VK_TRUE;
  info.oldSwapchain = sc.swapchain;
  VkSwapchainKHR created = VK_NULL_HANDLE;
  VkResult r = vkCreateSwapchainKHR(device.device, &info, nullptr, &created);
  if (sc.swapchain) vkDestroySwapchainKHR(device.device, sc.swapchain, nullptr);
  sc.swapchain = VK_NULL_HANDLE;
  if (r != VK_SUCCESS) return vulkanError("vkCreateSwapchainKHR", r);
  sc.swapchain = created;
  sc.format = format;
  sc.present_mode = info.presentMode;
  sc.extent = extent;
  sc.min_image_count = image_count;
  return okStatus();
}

// sc.images of the swapchain, the depth buffer and (samples > 1) the multisampled colour attachment.
Status createAttachments(Device& device, VkSampleCountFlagBits samples, Swapchain& sc) {
  const VkExtent2D extent = sc.extent;
  uint32_t count = 0;
  VK_CHECK(vkGetSwapchainImagesKHR(device.device, sc.swapchain, &count, nullptr));
  sc.images.resize(count);
  VK_CHECK(vkGetSwapchainImagesKHR(device.device, sc.swapchain, &count, sc.images.data()));
  const bool msaa = samples != VK_SAMPLE_COUNT_1_BIT;
  auto depth = createImage(device, extent.width, extent.height, kDepthFormat,
                           VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_SAMPLED_BIT, samples);
  if (!depth) return depth.error();
  sc.depth = std::move(*depth);
  if (msaa) {
    auto color = createImage(device, extent.width, extent.height, sc.format.format,
                             VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSIENT_ATTACHMENT_BIT, samples);
    if (!color) return color.error();
    sc.color = std::move(*color);
  }
  return okStatus();
}

// Per swapchain image: its view, its framebuffer of `render_pass` and its render_finished semaphore.
Status createFramebuffers(Device& device, VkRenderPass render_pass, bool msaa, Swapchain& sc) {
  const VkExtent2D extent = sc.extent;
  for (VkImage image : sc.images) {
    VkImageViewCreateInfo view_info{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view_info.image = image;
    view_info.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view_info.format = sc.format.format;
    view_info.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view = VK_NULL_HANDLE;
    VK_CHECK(vkCreateImageView(device.device, &view_info, nullptr, &view));
    sc.views.push_back(view);
    VkImageView attachments[3] = {msaa ? sc.color.view : view, sc.depth.view, view};
    VkFramebufferCreateInfo fb{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fb.renderPass = render_pass;
    fb.attachmentCount = msaa ? 3 : 2;
    fb.pAttachments = attachments;
    fb.width = extent.width;
    fb.height = extent.height;
    fb.layers = 1;
    VkFramebuffer framebuffer = VK_NULL_HANDLE;
    VK_CHECK(vkCreateFramebuffer(device.device, &fb, nullptr, &framebuffer));
    sc.framebuffers.push_back(framebuffer);
    VkSemaphoreCreateInfo sem_info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VkSemaphore sem = VK_NULL_HANDLE;
    VK_CHECK(vkCreateSemaphore(device.device, &sem_info, nullptr, &sem));
    sc.render_finished.push_back(sem);
  }
  return okStatus();
}

}  // namespace

Status createSwapchain(Device& device, VkRenderPass render_pass, uint32_t width, uint32_t height, bool vsync,
                       VkSampleCountFlagBits samples, Swapchain& sc) {
  auto format = surfaceFormat(device);
  if (!format) return format.error();
  VkSurfaceCapabilitiesKHR caps{};
  std::vector<VkPresentModeKHR> modes;
  if (Status st = querySurface(device, caps, modes); !st) return st.error();
  const VkExtent2D extent = swapchainExtent(caps, width, height);
  if (extent.width == 0 || extent.height == 0)
    return makeError(ErrorCode::Vulkan, "swapchain: the window has no area (minimized)");
  uint32_t image_count = std::max(caps.minImageCount + 1, 2u);
  if (caps.maxImageCount > 0) image_count = std::min(image_count, caps.maxImageCount);
  if (Status st = replaceSwapchain(device, *format, caps, modes, extent, image_count, vsync, sc); !st)
    return st.error();
  if (Status st = createAttachments(device, samples, sc); !st) return st.error();
  return createFramebuffers(device, render_pass, samples != VK_SAMPLE_COUNT_1_BIT, sc);
}

}  // namespace mcgim::viewer
