// Window presentation for the viewer: the swapchain of a VK_KHR_surface (GLFW's xcb surface), its depth
// buffer and framebuffers for the viewer's render pass, recreated on resize; vsync = FIFO, otherwise MAILBOX,
// else IMMEDIATE, else FIFO (always available).
#pragma once

#include <vulkan/vulkan.h>

#include <vector>

#include "device.h"
#include "resources.h"

namespace mcgim::viewer {

// Present mode for `vsync` among those the surface offers (GPU-free, testable).
VkPresentModeKHR choosePresentMode(const std::vector<VkPresentModeKHR>& available, bool vsync);
// B8G8R8A8_UNORM or R8G8B8A8_UNORM (UNORM like the engine's offscreen target), else the first offered.
VkSurfaceFormatKHR chooseSurfaceFormat(const std::vector<VkSurfaceFormatKHR>& available);

// Colour (cleared, ending in PRESENT_SRC_KHR) + depth (kDepthFormat, cleared) in one subpass: the engine's
// pipelines, the viewer's highlight and Dear ImGui 1.86 (which needs a VkRenderPass) all draw in it. With
// `samples` > 1 (MSAA): attachment 0 is a multisampled colour, 1 a multisampled depth, and 2 the swapchain image,
// which the subpass resolves into.
Result<VkRenderPass> createViewerRenderPass(Device& device, VkFormat color_format,
                                            VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT);
// The largest sample count up to `wanted` that the device offers for both colour and depth framebuffers.
VkSampleCountFlagBits supportedSamples(const Device& device, int wanted);

struct Swapchain {
  VkDevice device = VK_NULL_HANDLE;
  VkSwapchainKHR swapchain = VK_NULL_HANDLE;
  VkSurfaceFormatKHR format{};
  VkPresentModeKHR present_mode = VK_PRESENT_MODE_FIFO_KHR;
  VkExtent2D extent{};
  uint32_t min_image_count = 2;
  std::vector<VkImage> images;
  std::vector<VkImageView> views;
  std::vector<VkFramebuffer> framebuffers;
  std::vector<VkSemaphore> render_finished;  // one per image: signalled by its submit, waited by its present
  Image depth;
  Image color;  // samples > 1: the multisampled colour attachment, shared by the frames like the depth buffer

  Swapchain() = default;
  Swapchain(const Swapchain&) = delete;
  Swapchain& operator=(const Swapchain&) = delete;
  ~Swapchain() { destroy(); }
  void destroy();
  // Everything but the VkSwapchainKHR (kept as oldSwapchain of the next one).
  void destroyViews();
};

// The surface's format for createViewerRenderPass (the first call decides it for the window's lifetime).
Result<VkSurfaceFormatKHR> surfaceFormat(Device& device);
// (Re)creates `sc` for a framebuffer of width×height (clamped to the surface's limits), retiring the old
// swapchain. The caller waits for the device to be idle first. ErrorCode::Vulkan on failure.
// `samples` must be the render pass's.
Status createSwapchain(Device& device, VkRenderPass render_pass, uint32_t width, uint32_t height, bool vsync,
                       VkSampleCountFlagBits samples, Swapchain& sc);

}  // namespace mcgim::viewer
