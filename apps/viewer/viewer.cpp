#include "viewer.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>

#include "gpu_texture.h"
#include "lod.h"
#include "mcgim_file.h"
#include "metrics.h"
#include "png.h"
#include "swapchain.h"
#include "texture.h"
#include "viewer_model.h"
#include "viewer_passes.h"
#include "viewer_scene.h"

namespace mcgim {

namespace {

using viewer::ChartRow;
using viewer::ModelStats;
using Clock = std::chrono::steady_clock;

constexpr int kFramesInFlight = 2;
constexpr float kClear[4] = {0.16f, 0.17f, 0.20f, 1.0f};  // the engine's offscreen clear colour
constexpr float kPanelWidth = 420;                        // the overlay panel, at (8, 8), full height
constexpr float kHighlight[4] = {1.0f, 0.85f, 0.15f, 0.55f};

// Progress of the background load/build, read by the window every frame (mcgim::Progress, builder/common.h).
class LoadProgress : public Progress {
 public:
  void stage(std::string_view name) override {
    std::lock_guard lock(mutex_);
    stage_ = std::string(name);
    fraction_ = 0;
  }
  void update(double fraction) override { fraction_ = fraction; }
  bool cancelled() const override { return cancel_; }
  void cancel() { cancel_ = true; }
  std::string stageName() const {
    std::lock_guard lock(mutex_);
    return stage_;
  }
  double fraction() const { return fraction_; }

 private:
  mutable std::mutex mutex_;
  std::string stage_ = "load";
  std::atomic<double> fraction_{0};
  std::atomic<bool> cancel_{false};
};

// What the background thread hands to the window.
struct LoadedModel {
  GeometryImage image;                  // level 0
  std::vector<GeometryImage> coarser;   // levels 1, 2, ... of a chain
  std::vector<size_t> level_triangles;  // per level, 0 first
  std::optional<Mesh> source;           // the mesh it was built from, when known (PSNR, --draw-source)
  std::optional<Atlas> atlas;           // when built here
  BuildReport report;
  bool built = false;
  ModelStats stats;
  std::vector<ChartRow> rows;
  size_t expected_triangles = 0;
  std::string path;
  double seconds = 0;
};

// The MCGIM header's source path as written (relative to the working directory of `mcgim build`), else
// relative to the MCGIM's folder or one of its three nearest ancestors; empty when none is a file.
std::string findSource(const std::string& source, const std::string& mcgim_path) {
  if (source.empty()) return {};
  std::error_code ec;
  std::filesystem::path s(source);
  if (std::filesystem::is_regular_file(s, ec)) return source;
  if (s.is_absolute()) return {};
  std::filesystem::path dir = std::filesystem::absolute(mcgim_path, ec).parent_path();
  for (int up = 0; up < 4 && !dir.empty(); ++up, dir = dir.parent_path()) {
    std::filesystem::path candidate = dir / s;
    if (std::filesystem::is_regular_file(candidate, ec)) return candidate.string();
    if (dir == dir.root_path()) break;
  }
  return {};
}

Result<LoadedModel> loadModel(const std::string& path, std::optional<Mesh> rebuild_from, const BuildOptions& options,
                              LoadProgress& progress) {
  auto start = Clock::now();
  LoadedModel m;
  m.path = path;
  if (!rebuild_from && isMcgimPath(path)) {
    progress.stage("read MCGIM");
    auto levels = readMcgimLevels(path);
    if (!levels) return levels.error();
    m.image = std::move(levels->front());
    for (size_t k = 1; k < levels->size(); ++k) m.coarser.push_back(std::move((*levels)[k]));
    // The source mesh, when its file can be found (for PSNR and the mesh comparison).
    std::string source = findSource(m.image.source, path);
    if (!source.empty()) {
      progress.stage("load source mesh");
      if (auto mesh = loadMesh(source)) m.source = std::move(*mesh);
    }
  } else {
    if (rebuild_from) {
      m.source = std::move(rebuild_from);
    } else {
      progress.stage("load");
      auto mesh = loadMesh(path);
      if (!mesh) return mesh.error();
      m.source = std::move(*mesh);
    }
    BuildArtifacts artifacts;
    auto image = build(*m.source, options, progress, &m.report, &artifacts);
    if (!image) return image.error();
    m.image = std::move(*image);
    m.atlas = std::move(artifacts.atlas);
    m.built = true;
  }
  progress.stage("statistics");
  Reconstruction rec = reconstruct(m.image);
  m.expected_triangles = rec.triangles.size();
  m.level_triangles.push_back(m.expected_triangles);
  for (const GeometryImage& level : m.coarser) m.level_triangles.push_back(measureReconstruction(level).triangles);
  m.stats = viewer::modelStats(m.image, m.atlas ? &*m.atlas : nullptr);
  m.rows = viewer::chartTable(m.image, rec, m.atlas ? &*m.atlas : nullptr);
  m.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return m;
}

// Geometry and normal PSNR of the MCGIM's §3 reconstruction against its source (builder/metrics.h).
DistanceReport measurePsnr(const Mesh& source, const GeometryImage& image, size_t samples) {
  std::vector<uint32_t> vertex_sample;
  Mesh approx = reconstructionMesh(image, false, &vertex_sample);
  CompareOptions options;
  options.samples = samples;
  return compareSurfaces(source, {}, approx, vertexSampleNormals(image, vertex_sample), options);
}

// A background job with a result slot the window polls.
template <class T>
struct Job {
  std::thread thread;
  std::mutex mutex;
  std::optional<T> result;
  bool running = false;

  void join() {
    if (thread.joinable()) thread.join();
    running = false;
  }
  std::optional<T> take() {
    std::lock_guard lock(mutex);
    std::optional<T> r = std::move(result);
    result.reset();
    return r;
  }
};

struct SourceMeshGpu {
  Buffer vertices, indices;
  uint32_t index_count = 0;
};

Result<SourceMeshGpu> uploadSourceMesh(Device& device, const Mesh& mesh) {
  std::vector<Vec3> normals = vertexNormals(mesh);
  std::vector<gpu::GpuVertex> vertices(mesh.positions.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    const Vec3& p = mesh.positions[i];
    vertices[i].position = {float(p.x), float(p.y), float(p.z)};
    vertices[i].chart = 0;
    vertices[i].normal = {float(normals[i].x), float(normals[i].y), float(normals[i].z)};
    vertices[i].flags = 0;
  }
  std::vector<uint32_t> indices;
  indices.reserve(mesh.faces.size() * 3);
  for (const Face& f : mesh.faces) indices.insert(indices.end(), {uint32_t(f[0]), uint32_t(f[1]), uint32_t(f[2])});
  SourceMeshGpu g;
  if (vertices.empty() || indices.empty()) return makeError(ErrorCode::BadInput, "source mesh has no triangles");
  auto vb = createBuffer(device, vertices.size() * sizeof(gpu::GpuVertex),
                         VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!vb) return vb.error();
  g.vertices = std::move(*vb);
  auto ib = createBuffer(device, indices.size() * sizeof(uint32_t),
                         VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!ib) return ib.error();
  g.indices = std::move(*ib);
  if (auto s = uploadBuffer(device, g.vertices, vertices.data(), vertices.size() * sizeof(gpu::GpuVertex)); !s)
    return s.error();
  if (auto s = uploadBuffer(device, g.indices, indices.data(), indices.size() * sizeof(uint32_t)); !s) return s.error();
  g.index_count = uint32_t(indices.size());
  return g;
}

void checkImGuiVk(VkResult r) {
  if (r != VK_SUCCESS) std::fprintf(stderr, "mcgim view: ImGui Vulkan backend: %s\n", vkResultName(r));
}

std::string formatCount(size_t n) {
  const std::string digits = std::to_string(n);
  std::string s;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) s.push_back(',');
    s.push_back(digits[i]);
  }
  return s;
}

class Viewer {
 public:
  explicit Viewer(const ViewerOptions& options) : options_(options) {}
  ~Viewer();
  Result<ViewerReport> run();

 private:
  Status init();
  Status openWindow();
  Status createWindowDevice();
  Status createPipelines();
  Status createFrames();
  Status initImGui();
  Status recreateSwapchain();
  void startLoad(const std::string& path, std::optional<Mesh> rebuild_from);
  Status pollJobs();
  Status showModel(LoadedModel model);
  void startSceneLoad(const std::string& path);
  Status showScene(SceneInput input);
  bool shown() const { return model_.has_value() || scene_ != nullptr; }
  Status refreshPicture();
  void select(long chart);
  void drawUi(double frame_ms);
  void drawStatistics(double frame_ms);
  void drawChartTable();
  void drawGeometryImage();
  void handleCamera();
  Status renderFrame(bool screenshot);
  void recordScene(VkCommandBuffer cmd, uint32_t image_index);
  Status recordScreenshotCopy(VkCommandBuffer cmd, uint32_t image_index);
  Status runScriptedActions(int shown_frames, bool* dropped);
  void finishReport(int shown_frames);
  Status writeScreenshot(VkImage image);
  Result<long> chartUnder(int x, int y);
  Status pickAt(int x, int y);
  DrawInput drawInput() const;

  ViewerOptions options_;
  GLFWwindow* window_ = nullptr;
  bool glfw_ = false, imgui_glfw_ = false, imgui_vulkan_ = false, imgui_context_ = false;
  std::unique_ptr<Device> device_;
  std::unique_ptr<ExpandPipeline> expand_;
  std::unique_ptr<RenderPipelines> render_;
  std::unique_ptr<viewer::ViewerPipelines> passes_;
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkDescriptorPool imgui_pool_ = VK_NULL_HANDLE;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  viewer::Swapchain swapchain_;
  bool swapchain_dirty_ = true;
  bool vsync_ = true;
  VkSampleCountFlagBits samples_ = VK_SAMPLE_COUNT_1_BIT;
  struct Frame {
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkSemaphore image_available = VK_NULL_HANDLE;
  };
  Frame frames_[kFramesInFlight];
  uint32_t frame_index_ = 0;
  Status submitAndPresent(Frame& f, uint32_t image_index);
  Buffer screenshot_buffer_;

  // The model on screen, or the scene.
  std::optional<LoadedModel> model_;
  std::unique_ptr<viewer::SceneView> scene_;
  std::string scene_error_;  // a failure while recording a scene frame, reported after it
  Job<Result<SceneInput>> scene_load_;
  std::unique_ptr<GpuMcgim> gpu_;                   // level 0
  std::vector<std::unique_ptr<GpuMcgim>> coarser_;  // levels 1, 2, ...: uploaded and expanded with level 0
  std::vector<double> level_errors_;                // GpuMcgimChain::errors
  int forced_level_ = -1;                           // -1: the coarsest within one pixel (chooseLevel)
  size_t drawn_level_ = 0;
  size_t levelToDraw() const;
  std::optional<SourceMeshGpu> source_gpu_;
  std::unique_ptr<viewer::PickTarget> pick_target_;
  std::unique_ptr<viewer::PictureTexture> picture_ = std::make_unique<viewer::PictureTexture>();
  bool picture_dirty_ = false;
  long selected_ = -1;
  long hovered_chart_ = -1;  // under the resting cursor in 3D
  bool hover_pending_ = false;
  Clock::time_point hover_moved_{};
  RenderMode mode_ = RenderMode::Shaded;
  bool draw_source_ = false;
  // Texture mode: the MCGIM's k× texture from ViewerOptions::texture, when it fits the model.
  std::unique_ptr<GpuTexture> texture_;
  int texture_scale_ = 0;
  bool draw_texture_ = false;
  bool anisotropic_ = true;  // TextureFilter::Anisotropic, else one trilinear tap a pixel
  Status loadTexture();
  // Normal maps beside an MCGIM file (mcgim build --normal-map: STEM.normals<level>.png), one per level.
  std::vector<std::unique_ptr<GpuTexture>> normal_maps_;
  std::vector<int> normal_map_scales_;
  bool draw_normal_map_ = false;
  void loadNormalMaps();
  bool normalMapped() const { return draw_normal_map_ && !normal_maps_.empty() && !(draw_texture_ && texture_); }
  viewer::OrbitCamera orbit_;
  UpAxis up_ = UpAxis::PosY;  // the shown model's (ViewerOptions::up, else the MCGIM's recorded one)
  // The default framing about up_.
  CameraOptions framing() const {
    CameraOptions o;
    o.up = up_;
    return o;
  }
  Box3 bounds_;
  float picture_zoom_ = 1.0f;

  // Background work.
  LoadProgress* progress_ = nullptr;
  std::unique_ptr<LoadProgress> progress_owner_;
  Job<Result<LoadedModel>> load_;
  Job<DistanceReport> psnr_;
  std::optional<DistanceReport> psnr_report_;
  std::string status_line_;
  int build_charts_ = 0, build_budget_ = 0;
  std::string pending_drop_;
  std::string screenshot_request_;

  // Timing.
  std::vector<double> frame_ms_;
  double smoothed_ms_ = 0;
  ViewerReport report_;
  std::array<float, 4> picture_rect_{};         // of this frame's 2D view, ImGui display coordinates
  VkCommandBuffer recording_ = VK_NULL_HANDLE;  // the frame's command buffer while ImGui records into it
  friend void dropCallback(GLFWwindow*, int, const char**);
  friend void pictureCallback(const ImDrawList*, const ImDrawCmd*);
};

// Draws the 2D geometry-image view from inside ImGui's command stream (so later windows and tooltips cover it).
void pictureCallback(const ImDrawList*, const ImDrawCmd* draw) {
  auto* v = static_cast<Viewer*>(draw->UserCallbackData);
  if (!v->recording_ || !v->picture_) return;
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  const uint32_t w = v->swapchain_.extent.width, h = v->swapchain_.extent.height;
  const ImVec4 c = draw->ClipRect;
  int x0 = std::clamp(int(c.x * scale.x), 0, int(w)), y0 = std::clamp(int(c.y * scale.y), 0, int(h));
  int x1 = std::clamp(int(c.z * scale.x), 0, int(w)), y1 = std::clamp(int(c.w * scale.y), 0, int(h));
  if (x1 <= x0 || y1 <= y0) return;
  VkRect2D scissor{{x0, y0}, {uint32_t(x1 - x0), uint32_t(y1 - y0)}};
  const std::array<float, 4>& r = v->picture_rect_;
  viewer::recordPicture(v->recording_, *v->passes_, *v->picture_, r[0] * scale.x, r[1] * scale.y, r[2] * scale.x,
                        r[3] * scale.y, scissor, w, h);
}

void dropCallback(GLFWwindow* window, int count, const char** paths) {
  auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  if (v && count > 0) v->pending_drop_ = paths[0];
}

Viewer::~Viewer() {
  if (progress_) progress_->cancel();
  load_.join();
  scene_load_.join();
  psnr_.join();
  if (device_ && device_->device) vkDeviceWaitIdle(device_->device);
  if (imgui_vulkan_) ImGui_ImplVulkan_Shutdown();
  if (imgui_glfw_) ImGui_ImplGlfw_Shutdown();
  if (imgui_context_) ImGui::DestroyContext();
  scene_.reset();
  gpu_.reset();
  coarser_.clear();
  normal_maps_.clear();
  normal_map_scales_.clear();
  source_gpu_.reset();
  texture_.reset();
  pick_target_.reset();
  picture_.reset();
  screenshot_buffer_.reset();
  swapchain_.destroy();
  if (device_ && device_->device) {
    for (Frame& f : frames_) {
      if (f.fence) vkDestroyFence(device_->device, f.fence, nullptr);
      if (f.image_available) vkDestroySemaphore(device_->device, f.image_available, nullptr);
    }
    if (command_pool_) vkDestroyCommandPool(device_->device, command_pool_, nullptr);
    if (imgui_pool_) vkDestroyDescriptorPool(device_->device, imgui_pool_, nullptr);
    if (render_pass_) vkDestroyRenderPass(device_->device, render_pass_, nullptr);
  }
  passes_.reset();
  render_.reset();
  expand_.reset();
  device_.reset();
  if (window_) glfwDestroyWindow(window_);
  if (glfw_) glfwTerminate();
}

// glfw_ and window_ (resizable, no client API), with this Viewer as the window's user pointer.
Status Viewer::openWindow() {
  if (!glfwInit()) return makeError(ErrorCode::Io, "mcgim view: cannot open a window (glfwInit failed: no display?)");
  glfw_ = true;
  if (!glfwVulkanSupported()) return makeError(ErrorCode::Vulkan, "mcgim view: GLFW finds no Vulkan loader");
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  window_ = glfwCreateWindow(options_.width, options_.height, "mcgim view", nullptr, nullptr);
  if (!window_) return makeError(ErrorCode::Io, "mcgim view: glfwCreateWindow failed");
  glfwSetWindowUserPointer(window_, this);
  return okStatus();
}

// device_, with GLFW's instance extensions and a surface of window_; report_.device.
Status Viewer::createWindowDevice() {
  DeviceOptions device_options;
  device_options.name = options_.device;
  device_options.validation = options_.validation;
  uint32_t extension_count = 0;
  const char** extensions = glfwGetRequiredInstanceExtensions(&extension_count);
  for (uint32_t i = 0; i < extension_count; ++i) device_options.instance_extensions.emplace_back(extensions[i]);
  GLFWwindow* window = window_;
  device_options.make_surface = [window](VkInstance instance) {
    VkSurfaceKHR surface = VK_NULL_HANDLE;
    if (glfwCreateWindowSurface(instance, window, nullptr, &surface) != VK_SUCCESS) return VkSurfaceKHR(VK_NULL_HANDLE);
    return surface;
  };
  auto device = createDevice(device_options);
  if (!device) return device.error();
  device_ = std::move(*device);
  if (!device_->surface) return makeError(ErrorCode::Vulkan, "mcgim view: glfwCreateWindowSurface failed");
  report_.device = device_->name();
  return okStatus();
}

// samples_, render_pass_ for the surface's format, and the pipelines: expand_, render_ and passes_ (in it).
Status Viewer::createPipelines() {
  auto format = viewer::surfaceFormat(*device_);
  if (!format) return format.error();
  samples_ = viewer::supportedSamples(*device_, options_.msaa);
  auto pass = viewer::createViewerRenderPass(*device_, format->format, samples_);
  if (!pass) return pass.error();
  render_pass_ = *pass;
  auto expand = createExpandPipeline(*device_);
  if (!expand) return expand.error();
  expand_ = std::move(*expand);
  auto render = createRenderPipelines(*device_, format->format, kDepthFormat, render_pass_, samples_);
  if (!render) return render.error();
  render_ = std::move(*render);
  auto passes = viewer::createViewerPipelines(*device_, render_pass_, samples_);
  if (!passes) return passes.error();
  passes_ = std::move(*passes);
  return okStatus();
}

// command_pool_ and, per frame in flight, its command buffer, fence (created signalled) and image_available.
Status Viewer::createFrames() {
  VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool_info.queueFamilyIndex = device_->queue_family;
  VK_CHECK(vkCreateCommandPool(device_->device, &pool_info, nullptr, &command_pool_));
  for (Frame& f : frames_) {
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = command_pool_;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VK_CHECK(vkAllocateCommandBuffers(device_->device, &alloc, &f.cmd));
    VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    fence.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VK_CHECK(vkCreateFence(device_->device, &fence, nullptr, &f.fence));
    VkSemaphoreCreateInfo sem{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VK_CHECK(vkCreateSemaphore(device_->device, &sem, nullptr, &f.image_available));
  }
  return okStatus();
}

// Dear ImGui 1.86: GLFW input, Vulkan drawing inside render_pass_, fonts uploaded by our own command buffer.
Status Viewer::initImGui() {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  imgui_context_ = true;
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  if (!ImGui_ImplGlfw_InitForVulkan(window_, true))
    return makeError(ErrorCode::Internal, "ImGui GLFW backend init failed");
  imgui_glfw_ = true;
  glfwSetDropCallback(window_, dropCallback);
  VkDescriptorPoolSize sizes[1] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16}};
  VkDescriptorPoolCreateInfo dp{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dp.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  dp.maxSets = 16;
  dp.poolSizeCount = 1;
  dp.pPoolSizes = sizes;
  VK_CHECK(vkCreateDescriptorPool(device_->device, &dp, nullptr, &imgui_pool_));
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = device_->instance;
  info.PhysicalDevice = device_->physical;
  info.Device = device_->device;
  info.QueueFamily = device_->queue_family;
  info.Queue = device_->queue;
  info.DescriptorPool = imgui_pool_;
  info.Subpass = 0;
  info.MinImageCount = swapchain_.min_image_count;
  info.ImageCount = uint32_t(swapchain_.images.size());
  info.MSAASamples = samples_;
  info.CheckVkResultFn = checkImGuiVk;
  if (!ImGui_ImplVulkan_Init(&info, render_pass_))
    return makeError(ErrorCode::Vulkan, "ImGui Vulkan backend init failed");
  imgui_vulkan_ = true;
  if (auto s = submitAndWait(*device_, [](VkCommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); }); !s)
    return s;
  ImGui_ImplVulkan_DestroyFontUploadObjects();
  return okStatus();
}

Status Viewer::init() {
  auto mode = parseRenderMode(options_.mode);
  if (!mode) return mode.error();
  mode_ = *mode;
  vsync_ = options_.vsync;
  draw_source_ = options_.draw_source;
  draw_texture_ = !options_.texture.empty();
  build_charts_ = options_.build.chartify.charts;
  build_budget_ = int(options_.build.pack.budget);
  if (options_.width < 1 || options_.height < 1)
    return makeError(ErrorCode::BadUsage, "window size " + std::to_string(options_.width) + "x" +
                                              std::to_string(options_.height) + " has no area");
  if (auto s = openWindow(); !s) return s;
  if (auto s = createWindowDevice(); !s) return s;
  if (auto s = createPipelines(); !s) return s;
  if (auto s = createFrames(); !s) return s;
  int fb_w = 0, fb_h = 0;
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  if (auto s =
          viewer::createSwapchain(*device_, render_pass_, uint32_t(fb_w), uint32_t(fb_h), vsync_, samples_, swapchain_);
      !s)
    return s;
  swapchain_dirty_ = false;
  return initImGui();
}

Status Viewer::recreateSwapchain() {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  if (w == 0 || h == 0) return okStatus();  // minimized: wait until it has an area again
  VK_CHECK(vkDeviceWaitIdle(device_->device));
  if (auto s = viewer::createSwapchain(*device_, render_pass_, uint32_t(w), uint32_t(h), vsync_, samples_, swapchain_);
      !s)
    return s;
  ImGui_ImplVulkan_SetMinImageCount(swapchain_.min_image_count);
  pick_target_.reset();
  swapchain_dirty_ = false;
  return okStatus();
}

void Viewer::startLoad(const std::string& path, std::optional<Mesh> rebuild_from) {
  if (progress_) progress_->cancel();
  load_.join();
  progress_owner_ = std::make_unique<LoadProgress>();
  progress_ = progress_owner_.get();
  BuildOptions options = options_.build;
  options.chartify.charts = build_charts_;
  options.pack.budget = size_t(std::max(16, build_budget_));
  status_line_.clear();
  load_.running = true;
  LoadProgress* progress = progress_;
  load_.thread = std::thread([this, path, options, progress, mesh = std::move(rebuild_from)]() mutable {
    Result<LoadedModel> r = loadModel(path, std::move(mesh), options, *progress);
    std::lock_guard lock(load_.mutex);
    load_.result = std::move(r);
  });
}

Status Viewer::pollJobs() {
  if (scene_load_.running) {
    std::optional<Result<SceneInput>> r = scene_load_.take();
    if (r) {
      scene_load_.join();
      if (!r->ok()) {
        status_line_ = r->error().message;
        if (!shown() && options_.frames > 0) return r->error();
      } else if (auto s = showScene(std::move(r->value())); !s) {
        return s;
      }
    }
  }
  if (load_.running) {
    std::optional<Result<LoadedModel>> r = load_.take();
    if (r) {
      load_.join();
      if (!r->ok()) {
        status_line_ = r->error().message;
        if (!shown() && options_.frames > 0) return r->error();
      } else if (auto s = showModel(std::move(r->value())); !s) {
        return s;
      }
    }
  }
  if (psnr_.running) {
    std::optional<DistanceReport> r = psnr_.take();
    if (r) {
      psnr_.join();
      psnr_report_ = *r;
    }
  }
  return okStatus();
}

// Loads (and builds the meshes of) the scene file or --grid scene `path` in the background.
void Viewer::startSceneLoad(const std::string& path) {
  if (progress_) progress_->cancel();
  load_.join();
  scene_load_.join();
  progress_owner_ = std::make_unique<LoadProgress>();
  progress_ = progress_owner_.get();
  status_line_.clear();
  scene_load_.running = true;
  LoadProgress* progress = progress_;
  UpAxis up = options_.up.value_or(UpAxis::PosY);
  if (!options_.up && isMcgimPath(path))
    if (auto first = readMcgim(path)) up = recordedUp(*first);
  scene_load_.thread = std::thread([this, path, up, progress, options = options_.build, grid = options_.grid] {
    Result<SceneInput> r = loadSceneInput(path, grid, up, options, *progress, nullptr);
    std::lock_guard lock(scene_load_.mutex);
    scene_load_.result = std::move(r);
  });
  up_ = up;
}

// Uploads the scene and frames it; the model shown before goes.
Status Viewer::showScene(SceneInput input) {
  psnr_.join();
  VK_CHECK(vkDeviceWaitIdle(device_->device));
  model_.reset();
  gpu_.reset();
  coarser_.clear();
  source_gpu_.reset();
  texture_.reset();
  normal_maps_.clear();
  selected_ = hovered_chart_ = -1;
  const std::string path = input.scene.path.empty() ? options_.file : input.scene.path;
  auto scene =
      viewer::SceneView::create(*device_, *expand_, render_pass_, swapchain_.format.format, samples_, std::move(input));
  if (!scene) return scene.error();
  scene_ = std::move(*scene);
  scene_->cull = options_.cull;
  scene_->occlusion = options_.occlusion;
  scene_->level = options_.level;
  bounds_ = scene_->bounds();
  report_.up = upAxisName(up_);
  VkExtent2D e = swapchain_.extent;
  orbit_ = viewer::frameOrbit(bounds_, e.height ? double(e.width) / e.height : 1.0, framing());
  report_.shown_file = path;
  ++report_.models_shown;
  glfwSetWindowTitle(window_, ("mcgim view: " + path).c_str());
  return okStatus();
}

Status Viewer::showModel(LoadedModel model) {
  psnr_.join();
  psnr_report_.reset();
  VK_CHECK(vkDeviceWaitIdle(device_->device));
  scene_.reset();
  gpu_.reset();
  source_gpu_.reset();
  texture_.reset();
  if (model.expected_triangles == 0) {
    status_line_ = model.path + ": the MCGIM has no triangles to draw";
    if (options_.frames > 0) return makeError(ErrorCode::BadInput, status_line_);
    return okStatus();
  }
  auto gpu = uploadMcgim(*device_, *expand_, model.image);
  if (!gpu) return gpu.error();
  gpu_ = std::move(*gpu);
  if (auto s = expand(*device_, *expand_, *gpu_); !s) return s;
  for (const GeometryImage& level : model.coarser) {
    auto c = uploadMcgim(*device_, *expand_, level);
    if (!c) return c.error();
    if (auto s = expand(*device_, *expand_, **c); !s) return s;
    coarser_.push_back(std::move(*c));
  }
  {
    std::vector<std::optional<SourceError>> errors{model.image.error};
    for (const GeometryImage& level : model.coarser) errors.push_back(level.error);
    level_errors_ = levelErrors(gpu_->bounds.empty() ? 0.0 : gpu_->bounds.diagonal(), errors);
  }
  forced_level_ = options_.level;
  if (forced_level_ > int(model.coarser.size())) {
    status_line_ = model.path + ": no level " + std::to_string(forced_level_) + " (it has " +
                   std::to_string(model.coarser.size() + 1) + ")";
    if (options_.frames > 0 && report_.models_shown == 0) return makeError(ErrorCode::BadUsage, status_line_);
    forced_level_ = -1;
  }
  if (model.source) {
    auto src = uploadSourceMesh(*device_, *model.source);
    if (src) source_gpu_ = std::move(*src);
  }
  bounds_ = gpu_->bounds;
  up_ = options_.up.value_or(recordedUp(model.image));
  report_.up = upAxisName(up_);
  VkExtent2D e = swapchain_.extent;
  orbit_ = viewer::frameOrbit(bounds_, e.height ? double(e.width) / e.height : 1.0, framing());
  selected_ = -1;
  hovered_chart_ = -1;
  report_.triangles = model.expected_triangles;
  report_.shown_file = model.path;
  ++report_.models_shown;
  model_ = std::move(model);
  picture_dirty_ = true;
  if (model_->source && options_.psnr_samples > 0) {
    psnr_.running = true;
    const Mesh* source = &*model_->source;
    const GeometryImage* image = &model_->image;
    size_t samples = options_.psnr_samples;
    psnr_.thread = std::thread([this, source, image, samples] {
      DistanceReport r = measurePsnr(*source, *image, samples);
      std::lock_guard lock(psnr_.mutex);
      psnr_.result = r;
    });
  }
  glfwSetWindowTitle(window_, ("mcgim view: " + model_->path).c_str());
  loadNormalMaps();
  draw_normal_map_ = options_.normal_map && !normal_maps_.empty();
  if (options_.normal_map && normal_maps_.empty() && options_.frames > 0 && report_.models_shown <= 1)
    return makeError(ErrorCode::BadInput, model_->path + ": no normal maps beside it (mcgim build --normal-map K)");
  return loadTexture();
}

// The texture of --texture, mip levels built per chart coverage (builder/texture.h); a texture that does not fit
// the model is reported in the window (an error for the first model of a scripted run; models dropped or rebuilt
// later are shown untextured).
Status Viewer::loadTexture() {
  if (options_.texture.empty() || !model_) return okStatus();
  auto refuse = [&](const Error& e) -> Status {
    status_line_ = e.message;
    if (options_.frames > 0 && report_.models_shown <= 1) return e;
    return okStatus();
  };
  auto png = readPng(options_.texture);
  if (!png) return refuse(png.error());
  RgbaImage level0{png->width, png->height, std::move(png->rgba)};
  auto scale = textureScaleFor(model_->image, level0, options_.texture);
  if (!scale) return refuse(scale.error());
  auto texture = uploadTexture(*device_, *render_, mcgimMipChain(level0), TextureAddress::Clamp);
  if (!texture) return refuse(texture.error());
  texture_ = std::move(*texture);
  texture_scale_ = *scale;
  return okStatus();
}

// All or nothing: a chain shades with normal maps only when every level has its own.
void Viewer::loadNormalMaps() {
  if (!model_ || model_->built || !isMcgimPath(model_->path)) return;
  std::vector<std::unique_ptr<GpuTexture>> maps;
  std::vector<int> scales;
  for (size_t k = 0; k <= model_->coarser.size(); ++k) {
    const std::string path = normalMapPath(model_->path, k);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return;
    auto png = readPng(path);
    if (!png) return;
    RgbaImage map{png->width, png->height, std::move(png->rgba)};
    const GeometryImage& level = k == 0 ? model_->image : model_->coarser[k - 1];
    auto scale = textureScaleFor(level, map, path);
    if (!scale) {
      status_line_ = scale.error().message;
      return;
    }
    auto texture = uploadTexture(*device_, *render_, mcgimMipChain(map), TextureAddress::Clamp);
    if (!texture) {
      status_line_ = texture.error().message;
      return;
    }
    maps.push_back(std::move(*texture));
    scales.push_back(*scale);
  }
  normal_maps_ = std::move(maps);
  normal_map_scales_ = std::move(scales);
}

Status Viewer::refreshPicture() {
  if (!model_ || !picture_dirty_) return okStatus();
  picture_dirty_ = false;
  VK_CHECK(vkDeviceWaitIdle(device_->device));
  std::vector<uint8_t> rgba =
      viewer::geometryImagePicture(model_->image, selected_ >= 0 ? uint32_t(selected_) : viewer::kNoChart);
  return viewer::updatePicture(*device_, *passes_, *picture_, rgba, uint32_t(model_->image.width),
                               uint32_t(model_->image.height));
}

void Viewer::select(long chart) {
  if (model_ && (chart < 0 || chart >= long(model_->image.chart_count))) chart = -1;
  if (chart == selected_) return;
  selected_ = chart;
  picture_dirty_ = true;
}

// The level forced in the overlay, else the coarsest whose error projects to at most one pixel from the
// orbit camera; level 0 while textured (a k× texture follows level 0's grid).
size_t Viewer::levelToDraw() const {
  if (coarser_.empty() || (draw_texture_ && texture_)) return 0;
  if (forced_level_ >= 0) return std::min(size_t(forced_level_), coarser_.size());
  const Camera cam = viewer::toCamera(
      orbit_, swapchain_.extent.height ? double(swapchain_.extent.width) / double(swapchain_.extent.height) : 1.0);
  const Vec3 eye{cam.eye.x, cam.eye.y, cam.eye.z};
  return chooseLevel(level_errors_, distanceToBounds(eye, bounds_), orbit_.fov_deg * 3.14159265358979323846 / 180,
                     int(swapchain_.extent.height), 1.0);
}

DrawInput Viewer::drawInput() const {
  if (draw_source_ && source_gpu_)
    return {source_gpu_->vertices.buffer, source_gpu_->indices.buffer, source_gpu_->index_count, 1, VK_NULL_HANDLE};
  if (draw_texture_ && texture_) {
    DrawInput in = texturedDrawInput(*gpu_, *texture_, texture_scale_);
    if (!anisotropic_) in.max_anisotropy = 1;
    return in;
  }
  const GpuMcgim& level = drawn_level_ == 0 ? *gpu_ : *coarser_[drawn_level_ - 1];
  if (normalMapped()) return texturedDrawInput(level, *normal_maps_[drawn_level_], normal_map_scales_[drawn_level_]);
  return mcgim::drawInput(level);
}

Result<long> Viewer::chartUnder(int x, int y) {
  if (!gpu_) return -1L;
  VkExtent2D e = swapchain_.extent;
  if (!pick_target_ || pick_target_->width != e.width || pick_target_->height != e.height) {
    VK_CHECK(vkDeviceWaitIdle(device_->device));
    auto t = viewer::createPickTarget(*device_, e.width, e.height);
    if (!t) return t.error();
    pick_target_ = std::move(*t);
  }
  Camera cam = viewer::toCamera(orbit_, double(e.width) / e.height);
  auto chart = viewer::pickChart(*device_, *passes_, *pick_target_, mcgim::drawInput(*gpu_), cam, x, y);
  if (!chart) return chart.error();
  return *chart == gpu::kGpuUndefinedChart ? -1L : long(*chart);
}

Status Viewer::pickAt(int x, int y) {
  auto picked = chartUnder(x, y);
  if (!picked) return picked.error();
  report_.picked_chart = *picked;
  select(*picked);
  return okStatus();
}

void Viewer::handleCamera() {
  ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureKeyboard) {
    if (ImGui::IsKeyPressed(GLFW_KEY_R) && shown()) {
      VkExtent2D e = swapchain_.extent;
      orbit_ = viewer::frameOrbit(bounds_, double(e.width) / std::max(1u, e.height), framing());
    }
    if (ImGui::IsKeyPressed(GLFW_KEY_U) && shown()) {  // the next up axis, the view framed again
      up_ = UpAxis((int(up_) + 1) % int(kUpAxisNames.size()));
      VkExtent2D e = swapchain_.extent;
      orbit_ = viewer::frameOrbit(bounds_, double(e.width) / std::max(1u, e.height), framing());
      status_line_ = std::string("up axis ") + upAxisName(up_);
    }
    if (ImGui::IsKeyPressed(GLFW_KEY_F) && shown()) {  // frame all, keeping the direction
      viewer::OrbitCamera framed = viewer::frameOrbit(
          bounds_, double(swapchain_.extent.width) / std::max(1u, swapchain_.extent.height), framing());
      framed.yaw_deg = orbit_.yaw_deg;
      framed.pitch_deg = orbit_.pitch_deg;
      orbit_ = framed;
    }
    if (ImGui::IsKeyPressed(GLFW_KEY_P) || ImGui::IsKeyPressed(GLFW_KEY_F12)) screenshot_request_ = "mcgim_view.png";
    if (ImGui::IsKeyPressed(GLFW_KEY_V)) {
      vsync_ = !vsync_;
      swapchain_dirty_ = true;
    }
    for (int k = 0; k < 5; ++k)
      if (ImGui::IsKeyPressed(GLFW_KEY_1 + k)) mode_ = RenderMode(k);
    if (ImGui::IsKeyPressed(GLFW_KEY_T) && texture_) draw_texture_ = !draw_texture_;
    if (ImGui::IsKeyPressed(GLFW_KEY_C) && scene_) scene_->cull = !scene_->cull;
    if (ImGui::IsKeyPressed(GLFW_KEY_ESCAPE)) select(-1);
  }
  if (io.WantCaptureMouse || !shown()) return;
  // Blender/MeshLab style: left drag orbits, shift+left / middle / right drag pans, the wheel zooms.
  const double height = double(std::max(1u, swapchain_.extent.height));
  bool pan = ImGui::IsMouseDragging(ImGuiMouseButton_Middle) || ImGui::IsMouseDragging(ImGuiMouseButton_Right) ||
             (io.KeyShift && ImGui::IsMouseDragging(ImGuiMouseButton_Left));
  if (pan)
    viewer::panBy(orbit_, io.MouseDelta.x, io.MouseDelta.y, height);
  else if (ImGui::IsMouseDragging(ImGuiMouseButton_Left))
    viewer::orbitBy(orbit_, io.MouseDelta.x, io.MouseDelta.y);
  if (io.MouseWheel != 0) viewer::zoomBy(orbit_, io.MouseWheel);
  // Hovering: the chart under a resting cursor, read back from the chart-id attachment at most every 150 ms
  // (each read renders the id pass once and waits for it).
  const bool dragging = ImGui::IsMouseDown(ImGuiMouseButton_Left) || ImGui::IsMouseDown(ImGuiMouseButton_Right) ||
                        ImGui::IsMouseDown(ImGuiMouseButton_Middle);
  if (io.MouseDelta.x != 0 || io.MouseDelta.y != 0 || dragging) {
    hover_moved_ = Clock::now();
    hover_pending_ = !dragging;
    hovered_chart_ = -1;
  } else if (hover_pending_ && Clock::now() - hover_moved_ > std::chrono::milliseconds(150)) {
    hover_pending_ = false;
    int x = int(io.MousePos.x * io.DisplayFramebufferScale.x), y = int(io.MousePos.y * io.DisplayFramebufferScale.y);
    auto chart = chartUnder(x, y);
    hovered_chart_ = chart ? *chart : -1;
  }
  if (hovered_chart_ >= 0) ImGui::SetTooltip("chart %ld", hovered_chart_);
  // A click (press and release without dragging) picks the chart under the cursor.
  if (ImGui::IsMouseReleased(ImGuiMouseButton_Left) && !io.KeyShift &&
      ImGui::GetMouseDragDelta(ImGuiMouseButton_Left, 0.0f).x == 0 &&
      ImGui::GetMouseDragDelta(ImGuiMouseButton_Left, 0.0f).y == 0) {
    int x = int(io.MousePos.x * io.DisplayFramebufferScale.x), y = int(io.MousePos.y * io.DisplayFramebufferScale.y);
    if (auto s = pickAt(x, y); !s) status_line_ = s.error().message;
  }
}

void Viewer::drawStatistics(double frame_ms) {
  const ModelStats& s = model_->stats;
  ImGui::Text("%s", std::filesystem::path(model_->path).filename().string().c_str());
  ImGui::Text("grid %d x %d, %u charts", s.width, s.height, s.charts);
  ImGui::Text("defined samples %s, unique %s", formatCount(s.defined_samples).c_str(),
              formatCount(s.unique_samples).c_str());
  ImGui::Text("triangles %s", formatCount(s.triangles).c_str());
  if (!model_->coarser.empty()) {
    ImGui::Text("level %zu of %zu drawn: %s triangles", drawn_level_, model_->coarser.size() + 1,
                formatCount(model_->level_triangles[drawn_level_]).c_str());
    std::string items = "auto (1 pixel)";
    items.push_back('\0');
    for (size_t k = 0; k <= model_->coarser.size(); ++k) {
      items += "level " + std::to_string(k);
      items.push_back('\0');
    }
    int choice = forced_level_ + 1;
    ImGui::SetNextItemWidth(160);
    if (ImGui::Combo("level of detail", &choice, items.c_str())) forced_level_ = choice - 1;
  }
  ImGui::Text("packing efficiency %.1f%%", 100.0 * s.packing_efficiency);
  if (s.stretch_efficiency >= 0)
    ImGui::Text("stretch efficiency %.1f%%", 100.0 * s.stretch_efficiency);
  else
    ImGui::TextDisabled("stretch efficiency: not in the file");
  if (psnr_report_)
    ImGui::Text("PSNR geometry %.1f dB, normals %.1f dB", psnr_report_->geometry_psnr, psnr_report_->normal_psnr);
  else if (psnr_.running)
    ImGui::TextDisabled("PSNR: measuring (%s samples)...", formatCount(options_.psnr_samples).c_str());
  else
    ImGui::TextDisabled("PSNR: source mesh not known");
  ImGui::Text("frame %.2f ms (%.0f fps), %ux%u, %dx MSAA", frame_ms, frame_ms > 0 ? 1000.0 / frame_ms : 0.0,
              swapchain_.extent.width, swapchain_.extent.height, int(samples_));
  ImGui::TextDisabled("%s", report_.device.c_str());
}

void Viewer::drawChartTable() {
  ImGuiTableFlags flags =
      ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY | ImGuiTableFlags_BordersInnerV | ImGuiTableFlags_SizingFixedFit;
  if (!ImGui::BeginTable("charts", 5, flags, ImVec2(0, 150))) return;
  ImGui::TableSetupScrollFreeze(0, 1);
  ImGui::TableSetupColumn("id");
  ImGui::TableSetupColumn("colour");
  ImGui::TableSetupColumn("samples");
  ImGui::TableSetupColumn("area");
  ImGui::TableSetupColumn("stretch");
  ImGui::TableHeadersRow();
  ImGuiListClipper clipper;
  clipper.Begin(int(model_->rows.size()));
  while (clipper.Step()) {
    for (int i = clipper.DisplayStart; i < clipper.DisplayEnd; ++i) {
      const ChartRow& r = model_->rows[size_t(i)];
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      char label[32];
      std::snprintf(label, sizeof(label), "%u", r.id);
      if (ImGui::Selectable(label, selected_ == long(r.id), ImGuiSelectableFlags_SpanAllColumns))
        select(selected_ == long(r.id) ? -1 : long(r.id));
      ImGui::TableNextColumn();
      std::array<float, 3> c = viewer::chartColor(r.id);
      ImGui::ColorButton("##swatch", ImVec4(c[0], c[1], c[2], 1.0f), ImGuiColorEditFlags_NoTooltip, ImVec2(28, 0));
      ImGui::TableNextColumn();
      ImGui::Text("%zu", r.samples);
      ImGui::TableNextColumn();
      ImGui::Text("%.3g", r.area);
      ImGui::TableNextColumn();
      if (r.stretch >= 0)
        ImGui::Text("%.3f", r.stretch);
      else
        ImGui::TextDisabled("-");
    }
  }
  ImGui::EndTable();
}

void Viewer::drawGeometryImage() {
  if (!picture_->set) return;
  const GeometryImage& im = model_->image;
  ImGui::SliderFloat("zoom", &picture_zoom_, 0.25f, 16.0f, "%.2fx", ImGuiSliderFlags_Logarithmic);
  float avail = ImGui::GetContentRegionAvail().x;
  float base = avail / float(std::max(im.width, 1));
  ImVec2 size(float(im.width) * base * picture_zoom_, float(im.height) * base * picture_zoom_);
  ImGui::BeginChild("gim", ImVec2(0, std::min(size.y + 16.0f, 360.0f)), false, ImGuiWindowFlags_HorizontalScrollbar);
  if (ImGui::IsWindowHovered() && ImGui::GetIO().KeyCtrl && ImGui::GetIO().MouseWheel != 0)
    picture_zoom_ = std::clamp(picture_zoom_ * std::pow(1.25f, ImGui::GetIO().MouseWheel), 0.25f, 16.0f);
  ImVec2 origin = ImGui::GetCursorScreenPos();
  ImGui::Dummy(size);
  picture_rect_ = {origin.x, origin.y, origin.x + size.x, origin.y + size.y};
  ImGui::GetWindowDrawList()->AddCallback(pictureCallback, this);
  ImGui::GetWindowDrawList()->AddCallback(ImDrawCallback_ResetRenderState, nullptr);
  if (ImGui::IsItemHovered()) {
    ImVec2 m = ImGui::GetIO().MousePos;
    long i = viewer::sampleAt(im, (m.x - origin.x) / size.x, (m.y - origin.y) / size.y);
    if (i >= 0) {
      int x = int(i % im.width), y = int(i / im.width);
      ImGui::BeginTooltip();
      ImGui::Text("sample (%d, %d)", x, y);
      if (im.defined(size_t(i))) {
        const Float3& p = im.position[size_t(i)];
        ImGui::Text("chart %u", im.chart[size_t(i)]);
        ImGui::Text("position (%.5g, %.5g, %.5g)", p[0], p[1], p[2]);
      } else {
        ImGui::TextDisabled("undefined");
      }
      ImGui::EndTooltip();
      if (ImGui::IsItemClicked()) select(im.defined(size_t(i)) ? long(im.chart[size_t(i)]) : -1);
    }
  }
  ImGui::EndChild();
}

void Viewer::drawUi(double frame_ms) {
  ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(kPanelWidth, std::max(120.0f, io.DisplaySize.y - 16)), ImGuiCond_Always);
  ImGui::Begin("mcgim", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
  if (scene_) {
    ImGui::Text("%.2f ms a frame", frame_ms);
    scene_->drawUi();
  } else if (model_) {
    if (ImGui::CollapsingHeader("Statistics", ImGuiTreeNodeFlags_DefaultOpen)) drawStatistics(frame_ms);
  } else if (!load_.running && !scene_load_.running) {
    ImGui::TextWrapped("Drop an MCGIM (.exr) or a mesh on the window.");
  }
  if (!status_line_.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "%s", status_line_.c_str());
  if (ImGui::CollapsingHeader("Display", ImGuiTreeNodeFlags_DefaultOpen)) {
    const char* names[5] = {"shaded", "charts", "normals", "wireframe", "seams"};
    int m = int(mode_);
    for (int k = 0; k < 5; ++k) {
      if (k) ImGui::SameLine();
      ImGui::RadioButton(names[k], &m, k);
    }
    mode_ = RenderMode(m);
    if (ImGui::Checkbox("vsync", &vsync_)) swapchain_dirty_ = true;
    ImGui::SameLine();
    ImGui::BeginDisabled(!source_gpu_);
    ImGui::Checkbox("source mesh", &draw_source_);
    ImGui::EndDisabled();
    if (texture_) {
      ImGui::SameLine();
      ImGui::Checkbox("texture (T)", &draw_texture_);
      ImGui::SameLine();
      ImGui::BeginDisabled(!draw_texture_);
      ImGui::Checkbox("anisotropic", &anisotropic_);
      ImGui::EndDisabled();
    }
    if (!normal_maps_.empty()) {
      ImGui::SameLine();
      ImGui::Checkbox("normal map", &draw_normal_map_);
    }
    ImGui::SameLine();
    if (ImGui::Button("screenshot (P)")) screenshot_request_ = "mcgim_view.png";
    ImGui::TextDisabled("drag: orbit, shift/right drag: pan, wheel: zoom, R reset, F frame all");
  }
  if (ImGui::CollapsingHeader("Builder")) {
    ImGui::InputInt("charts", &build_charts_);
    ImGui::InputInt("budget", &build_budget_, 1024, 16384);
    build_charts_ = std::clamp(build_charts_, 1, 100000);
    build_budget_ = std::clamp(build_budget_, 16, 1 << 30);
    ImGui::BeginDisabled(load_.running || !model_ || !model_->source);
    if (ImGui::Button("Rebuild")) startLoad(model_->path, model_->source);
    ImGui::EndDisabled();
    if (model_ && !model_->source) ImGui::TextDisabled("(source mesh not known)");
  }
  if (model_) {
    if (ImGui::CollapsingHeader("Charts", ImGuiTreeNodeFlags_DefaultOpen)) drawChartTable();
    if (ImGui::CollapsingHeader("Geometry image", ImGuiTreeNodeFlags_DefaultOpen)) drawGeometryImage();
  }
  ImGui::End();

  if (load_.running && progress_) {
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f + kPanelWidth * 0.5f, io.DisplaySize.y * 0.5f),
                            ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(360, 0), ImGuiCond_Always);
    ImGui::Begin("Building", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    ImGui::Text("%s", progress_->stageName().c_str());
    ImGui::ProgressBar(float(progress_->fraction()), ImVec2(-1, 0));
    ImGui::End();
  }
}

// The frame's render pass into framebuffer `image_index`: the model (the engine's draw, the selected chart's
// highlight) and the ImGui overlay.
void Viewer::recordScene(VkCommandBuffer cmd, uint32_t image_index) {
  const uint32_t w = swapchain_.extent.width, h = swapchain_.extent.height;
  const Camera cam = viewer::toCamera(orbit_, double(w) / h);
  if (scene_) {
    // The scene's per-frame buffers are single: the other frames in flight complete first.
    for (uint32_t k = 0; k < kFramesInFlight; ++k)
      if (k != frame_index_) vkWaitForFences(device_->device, 1, &frames_[k].fence, VK_TRUE, UINT64_MAX);
    if (Status st = scene_->prepare(cmd, cam, int(h), orbit_.fov_deg * 3.14159265358979323846 / 180, swapchain_.depth);
        !st)
      scene_error_ = st.error().message;
  }
  VkClearValue clears[2]{};
  std::copy(kClear, kClear + 4, clears[0].color.float32);
  clears[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rp.renderPass = render_pass_;
  rp.framebuffer = swapchain_.framebuffers[image_index];
  rp.renderArea = {{0, 0}, swapchain_.extent};
  rp.clearValueCount = 2;
  rp.pClearValues = clears;
  vkCmdBeginRenderPass(cmd, &rp, VK_SUBPASS_CONTENTS_INLINE);
  if (scene_) scene_->draw(cmd, mode_, cam, w, h);
  if (gpu_) {
    drawn_level_ = levelToDraw();
    DrawInput input = drawInput();
    const bool textured = draw_texture_ && texture_ && !(draw_source_ && source_gpu_);
    const bool normal_mapped = normalMapped() && !(draw_source_ && source_gpu_);
    recordDraw(cmd, *render_, input, textured ? RenderMode::Texture : (normal_mapped ? RenderMode::NormalMap : mode_),
               cam, w, h);
    if (selected_ >= 0 && !(draw_source_ && source_gpu_))
      viewer::recordHighlight(cmd, *passes_, input, cam, uint32_t(selected_), kHighlight, w, h);
  }
  recording_ = cmd;
  ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), cmd);
  recording_ = VK_NULL_HANDLE;
  vkCmdEndRenderPass(cmd);
  if (scene_) scene_->finish(cmd, cam, swapchain_.depth);
}

// After the render pass: copies swapchain image `image_index` into screenshot_buffer_ (made for its size) and
// returns the image to PRESENT_SRC_KHR.
Status Viewer::recordScreenshotCopy(VkCommandBuffer cmd, uint32_t image_index) {
  const uint32_t w = swapchain_.extent.width, h = swapchain_.extent.height;
  VkDeviceSize bytes = VkDeviceSize(w) * h * 4;
  if (screenshot_buffer_.size != bytes) {
    auto b = createBuffer(*device_, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback);
    if (!b) return b.error();
    screenshot_buffer_ = std::move(*b);
  }
  VkImageMemoryBarrier barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  barrier.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  barrier.oldLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  barrier.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.image = swapchain_.images[image_index];
  barrier.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0,
                       nullptr, 0, nullptr, 1, &barrier);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {w, h, 1};
  vkCmdCopyImageToBuffer(cmd, barrier.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, screenshot_buffer_.buffer, 1,
                         &region);
  barrier.srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  barrier.dstAccessMask = 0;
  barrier.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  barrier.newLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0, 0, nullptr, 0,
                       nullptr, 1, &barrier);
  VkMemoryBarrier host{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  host.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &host, 0, nullptr, 0,
                       nullptr);
  return okStatus();
}

// Submits f.cmd (waiting for f.image_available, signalling the image's render_finished and f.fence) and
// presents image `image_index`; an out-of-date or suboptimal swapchain is marked dirty.
Status Viewer::submitAndPresent(Frame& f, uint32_t image_index) {
  VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  VkSemaphore done = swapchain_.render_finished[image_index];
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.waitSemaphoreCount = 1;
  submit.pWaitSemaphores = &f.image_available;
  submit.pWaitDstStageMask = &wait_stage;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &f.cmd;
  submit.signalSemaphoreCount = 1;
  submit.pSignalSemaphores = &done;
  VK_CHECK(vkQueueSubmit(device_->queue, 1, &submit, f.fence));
  VkPresentInfoKHR present{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  present.waitSemaphoreCount = 1;
  present.pWaitSemaphores = &done;
  present.swapchainCount = 1;
  present.pSwapchains = &swapchain_.swapchain;
  present.pImageIndices = &image_index;
  VkResult r = vkQueuePresentKHR(device_->queue, &present);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR)
    swapchain_dirty_ = true;
  else if (r != VK_SUCCESS)
    return vulkanError("vkQueuePresentKHR", r);
  return okStatus();
}

Status Viewer::renderFrame(bool screenshot) {
  Frame& f = frames_[frame_index_];
  VK_CHECK(vkWaitForFences(device_->device, 1, &f.fence, VK_TRUE, UINT64_MAX));
  uint32_t image_index = 0;
  VkResult r = vkAcquireNextImageKHR(device_->device, swapchain_.swapchain, UINT64_MAX, f.image_available,
                                     VK_NULL_HANDLE, &image_index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    swapchain_dirty_ = true;
    ImGui::EndFrame();
    return okStatus();
  }
  if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR) return vulkanError("vkAcquireNextImageKHR", r);
  ImGui::Render();
  VK_CHECK(vkResetFences(device_->device, 1, &f.fence));
  VK_CHECK(vkResetCommandBuffer(f.cmd, 0));
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(f.cmd, &begin));
  recordScene(f.cmd, image_index);
  if (!scene_error_.empty()) return makeError(ErrorCode::Vulkan, std::exchange(scene_error_, std::string()));
  if (screenshot)
    if (auto s = recordScreenshotCopy(f.cmd, image_index); !s) return s;
  VK_CHECK(vkEndCommandBuffer(f.cmd));
  if (auto s = submitAndPresent(f, image_index); !s) return s;
  frame_index_ = (frame_index_ + 1) % kFramesInFlight;
  if (screenshot) {
    VK_CHECK(vkWaitForFences(device_->device, 1, &f.fence, VK_TRUE, UINT64_MAX));
    return writeScreenshot(swapchain_.images[image_index]);
  }
  return okStatus();
}

Status Viewer::writeScreenshot(VkImage) {
  std::string path = std::move(screenshot_request_);
  screenshot_request_.clear();
  if (!screenshot_buffer_.coherent) {
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = screenshot_buffer_.memory;
    range.size = VK_WHOLE_SIZE;
    VK_CHECK(vkInvalidateMappedMemoryRanges(device_->device, 1, &range));
  }
  RenderedImage im;
  im.width = int(swapchain_.extent.width);
  im.height = int(swapchain_.extent.height);
  im.device = device_->name();
  const auto* bytes = static_cast<const uint8_t*>(screenshot_buffer_.mapped);
  im.rgba.assign(bytes, bytes + size_t(im.width) * im.height * 4);
  const VkFormat f = swapchain_.format.format;
  bool bgra = f == VK_FORMAT_B8G8R8A8_UNORM || f == VK_FORMAT_B8G8R8A8_SRGB;
  for (size_t i = 0; i < im.rgba.size(); i += 4) {
    if (bgra) std::swap(im.rgba[i], im.rgba[i + 2]);
    im.rgba[i + 3] = 255;
  }
  if (auto s = writePng(im, path); !s) return s;
  std::printf("mcgim view: screenshot %dx%d: %s\n", im.width, im.height, path.c_str());
  return okStatus();
}

// The scripted run's actions at frame `shown_frames` (counted in frames with the model shown): select, orbit,
// pick, resize, drop (once; *dropped), screenshot request.
Status Viewer::runScriptedActions(int shown_frames, bool* dropped) {
  if (shown_frames == 0 && options_.select_chart >= 0) select(options_.select_chart);
  if (shown_frames > 0) orbit_.yaw_deg += options_.orbit_deg / options_.frames;
  if (shown_frames == options_.frames - 1 && options_.pick_x >= 0)
    if (auto s = pickAt(options_.pick_x, options_.pick_y); !s) return s;
  if (options_.resize_width > 0 && shown_frames == options_.frames / 3)
    glfwSetWindowSize(window_, options_.resize_width, options_.resize_height);
  if (!options_.drop_file.empty() && !*dropped && shown_frames == options_.frames / 2) {
    const char* paths[1] = {options_.drop_file.c_str()};
    dropCallback(window_, 1, paths);
    *dropped = true;
  }
  if (shown_frames == options_.frames - 1 && !options_.screenshot.empty()) screenshot_request_ = options_.screenshot;
  return okStatus();
}

// report_ at the end of the run: frames, validation messages, what was drawn, the framebuffer, frame times.
void Viewer::finishReport(int shown_frames) {
  report_.frames = shown_frames;
  report_.validation_messages = device_->messageCount();
  report_.selected_chart = selected_;
  if (model_ && !model_->level_triangles.empty()) report_.triangles = model_->level_triangles[drawn_level_];
  report_.drawn_level = drawn_level_;
  report_.levels = model_ ? model_->coarser.size() + 1 : 0;
  if (draw_source_ && source_gpu_) report_.triangles = source_gpu_->index_count / 3;
  report_.drew_source = draw_source_ && source_gpu_;
  report_.drew_texture = draw_texture_ && texture_ && !report_.drew_source;
  report_.drew_normal_map = normalMapped() && !report_.drew_source;
  report_.msaa_samples = int(samples_);
  if (scene_) {
    const SceneStats& st = scene_->stats();
    report_.scene_instances = st.instances;
    report_.scene_tiles = st.tiles;
    report_.scene_tiles_drawn = st.tiles_drawn;
    report_.scene_draws = st.draws;
    report_.triangles = st.triangles_drawn;
    report_.culled = scene_->cull;
    report_.occlusion = scene_->cull && scene_->occlusion;
  }
  report_.framebuffer_width = int(swapchain_.extent.width);
  report_.framebuffer_height = int(swapchain_.extent.height);
  if (!frame_ms_.empty()) {
    double sum = 0;
    for (double v : frame_ms_) sum += v;
    report_.mean_frame_ms = sum / double(frame_ms_.size());
    std::vector<double> sorted = frame_ms_;
    std::sort(sorted.begin(), sorted.end());
    report_.median_frame_ms = sorted[sorted.size() / 2];
  }
}

Result<ViewerReport> Viewer::run() {
  if (auto s = init(); !s) return s.error();
  if (!options_.file.empty()) {
    if (isSceneInput(options_.file, options_.grid))
      startSceneLoad(options_.file);
    else
      startLoad(options_.file, std::nullopt);
  }
  const bool scripted = options_.frames > 0;
  const auto start = Clock::now();
  auto last = Clock::now();
  int shown_frames = 0;
  bool dropped = false;
  while (!glfwWindowShouldClose(window_)) {
    glfwPollEvents();
    if (!pending_drop_.empty()) {
      if (isScenePath(pending_drop_))
        startSceneLoad(pending_drop_);
      else
        startLoad(pending_drop_, std::nullopt);
      pending_drop_.clear();
    }
    if (auto s = pollJobs(); !s) return s.error();
    if (scripted && !shown() && std::chrono::duration<double>(Clock::now() - start).count() > options_.load_timeout_s)
      return makeError(ErrorCode::Internal, "mcgim view: " + options_.file + " was not shown within the load timeout");
    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window_, &fb_w, &fb_h);
    if (fb_w == 0 || fb_h == 0) {  // minimized
      if (!scripted)
        glfwWaitEventsTimeout(0.1);
      else
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    if (swapchain_dirty_ || uint32_t(fb_w) != swapchain_.extent.width || uint32_t(fb_h) != swapchain_.extent.height) {
      if (auto s = recreateSwapchain(); !s) return s.error();
      if (swapchain_dirty_) continue;
    }
    if (scripted && shown())
      if (auto s = runScriptedActions(shown_frames, &dropped); !s) return s.error();
    if (auto s = refreshPicture(); !s) return s.error();

    auto now = Clock::now();
    double ms = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    smoothed_ms_ = smoothed_ms_ > 0 ? 0.9 * smoothed_ms_ + 0.1 * ms : ms;
    ImGui_ImplVulkan_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    handleCamera();
    drawUi(smoothed_ms_);
    bool shot = !screenshot_request_.empty();
    bool had_model = shown();
    if (auto s = renderFrame(shot); !s) return s.error();
    if (had_model) {
      if (shown_frames > 0) frame_ms_.push_back(ms);
      ++shown_frames;
      // A scripted drop holds the exit until its load has finished (shown, or reported in the status line).
      const bool drop_pending = dropped && (load_.running || !pending_drop_.empty());
      if (scripted && shown_frames >= options_.frames && !drop_pending) break;
    }
  }
  VK_CHECK(vkDeviceWaitIdle(device_->device));
  finishReport(shown_frames);
  return report_;
}

}  // namespace

Result<ViewerReport> runViewer(const ViewerOptions& options) {
  Viewer viewer(options);
  return viewer.run();
}

}  // namespace mcgim
