// Scenes on the GPU: many instances of many MCGIMs (each a level chain), drawn with GPU-driven culling of
// grid tiles (engine/cull.h) and indirect draws. A frame is planned on the CPU (planSceneFrame: each
// instance's level of detail, the batches), culled on the GPU (recordSceneCull: no readback) and drawn with
// one vkCmdDrawIndexedIndirectCount a batch (recordSceneDraw). Unculled, the same batches draw every tile of
// every instance in the same order, so culling tiles changes no pixel that a culled tile would not have covered.
// gpu::kCullFaces also has the rasterizer drop the back faces of closed surfaces seen from outside: that changes
// only silhouette pixels where a back face tied the front face's depth (LESS_OR_EQUAL let the later one win).
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "cull.h"
#include "lod.h"
#include "renderer.h"

namespace mcgim {

// One instance: the asset (index into the chains given to uploadScene) and its transform.
struct SceneInstanceDesc {
  uint32_t asset = 0;
  gpu::GpuInstance transform{{0, 0, 0, 1}, {0, 0, 0, 1}};
};

// The world box of `bounds` moved by `transform` (its 8 corners).
Box3 transformBox(const Box3& bounds, const gpu::GpuInstance& transform);

struct GpuSceneAsset {
  std::unique_ptr<GpuMcgimChain> chain;
  std::vector<std::unique_ptr<GpuTiles>> tiles;  // per level
  std::vector<VkDescriptorSet> cull_sets;        // per level: cull.glsl's bindings with that level's tiles
  float orientation = 0;                         // surfaceOrientation of level 0
};

struct GpuScene {
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  std::vector<GpuSceneAsset> assets;
  std::vector<SceneInstanceDesc> instances;
  std::vector<Box3> instance_bounds;  // world boxes of level 0's defined samples
  Box3 bounds;                        // their union
  uint32_t max_items = 0, max_groups = 0, max_batches = 0;
  Buffer instance_buffer;                           // gpu::GpuInstance per instance
  Buffer lists;                                     // per frame: the batches' instance lists (host-written)
  Buffer flags, groups, offsets, commands, counts;  // cull.glsl's bindings 3..7
  Buffer counts_readback;                           // counts copied at the end of a culled frame
  std::unique_ptr<DepthPyramid> pyramid;            // cull.glsl's bindings 8-9 (a placeholder until attached)
  VkDescriptorSet draw_set = VK_NULL_HANDLE;        // the instances, for ScenePipelines

  GpuScene() = default;
  GpuScene(const GpuScene&) = delete;
  GpuScene& operator=(const GpuScene&) = delete;
  ~GpuScene();
};

// Uploads, expands and tiles every level of every asset (chains finest first) and the instances.
// ErrorCode::BadInput for no instance, an instance of a missing asset or an asset that cannot be drawn;
// ErrorCode::Vulkan for a device without multiDrawIndirect and drawIndirectFirstInstance.
Result<std::unique_ptr<GpuScene>> uploadScene(Device& device, const ExpandPipeline& expand, const CullPipeline& cull,
                                              const std::vector<std::vector<GeometryImage>>& assets,
                                              const std::vector<SceneInstanceDesc>& instances);

struct SceneViewOptions {
  bool cull = true;  // false: every tile of every instance, no compute pass
  uint32_t cull_flags = gpu::kCullFrustum | gpu::kCullCone | gpu::kCullFaces;
  int level = 0;                      // every instance at this level (clamped), or kAutoLevel
  double pixel_error = 1;             // kAutoLevel: the largest projected error, in pixels
  double fov_y = 0.6981317007977318;  // radians (40°), for kAutoLevel
  int viewport_height = 768;
  // vkCmdDrawIndexedIndirectCount where the device has it; false: the fallback (zero-count draws) everywhere.
  bool indirect_count = true;
};

// One batch: the instances drawn at one level of one asset; their items are instance × tile.
struct SceneBatch {
  uint32_t asset = 0, level = 0;
  bool cone = false;  // its instances allow the cone test (and the rasterizer's face culling)
  uint32_t list_offset = 0, instance_count = 0, tile_count = 0;
  uint32_t item_base = 0, group_base = 0, command_base = 0;
  uint32_t items() const { return instance_count * tile_count; }
};
struct ScenePlan {
  std::vector<SceneBatch> batches;  // by asset, then level, then cone
  std::vector<uint32_t> lists;      // instance indices, | gpu::kListConeAllowed where the cone test may drop tiles
  std::vector<uint32_t> levels;     // per instance, the level drawn
  bool cull = true;
  uint32_t cull_flags = 0;
  bool indirect_count = true;
};
// The levels and batches of a frame seen by `camera`. The cone test is allowed for an instance of a closed
// asset whose world box lies wholly beyond the near plane (where the near plane cuts a surface, or the eye is
// inside it, its back faces show).
ScenePlan planSceneFrame(const GpuScene& scene, const Camera& camera, const SceneViewOptions& options);
// Writes plan.lists into scene.lists (host memory; the GPU must not be reading the previous frame's).
void writeScenePlan(GpuScene& scene, const ScenePlan& plan);

struct ScenePipelines {
  VkDevice device = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;  // binding 0: the instances (vertex stage)
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline fill = VK_NULL_HANDLE, lines = VK_NULL_HANDLE;  // scene.vert + mesh.frag
  // The fill without the faces that point into a closed surface: VK_CULL_MODE_BACK_BIT for counter-clockwise
  // outward triangles (surfaceOrientation +1), FRONT for clockwise ones (−1).
  VkPipeline fill_outward = VK_NULL_HANDLE, fill_inward = VK_NULL_HANDLE;

  ScenePipelines() = default;
  ScenePipelines(const ScenePipelines&) = delete;
  ScenePipelines& operator=(const ScenePipelines&) = delete;
  ~ScenePipelines();
};
Result<std::unique_ptr<ScenePipelines>> createScenePipelines(Device& device, VkFormat color = kColorFormat,
                                                             VkFormat depth = kDepthFormat,
                                                             VkRenderPass render_pass = VK_NULL_HANDLE,
                                                             VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT);
// The scene's descriptor set for `pipelines` (allocated once, from the scene's pool).
Status bindScenePipelines(Device& device, const ScenePipelines& pipelines, GpuScene& scene);

// Binds a depth pyramid of `depth` (the render target's attachment) to the cull passes, unless one of it is
// bound; the GPU must not be using the scene's sets.
Status attachDepthPyramid(Device& device, const CullPipeline& cull, GpuScene& scene, const Image& depth);

// The cull passes of a culled plan (outside rendering), then a barrier to the indirect reads.
void recordSceneCull(VkCommandBuffer cmd, const CullPipeline& cull, const GpuScene& scene, const ScenePlan& plan,
                     const Camera& camera);
// The draws of the plan inside an active rendering (not a texture mode). After them, a culled plan's totals are
// copied to scene.counts_readback by recordSceneCountsCopy (outside rendering).
void recordSceneDraw(VkCommandBuffer cmd, const ScenePipelines& pipelines, const Device& device, const GpuScene& scene,
                     const ScenePlan& plan, RenderMode mode, const Camera& camera, uint32_t width, uint32_t height);
void recordSceneCountsCopy(VkCommandBuffer cmd, const GpuScene& scene, const ScenePlan& plan);

// What a frame submitted: items are (instance, tile) pairs.
struct SceneStats {
  size_t instances = 0;
  size_t tiles = 0, tiles_drawn = 0;
  size_t triangles = 0, triangles_drawn = 0;
  size_t draws = 0;  // indirect draws (runs of tiles) or, unculled, one per instance
};
// The figures of `plan`; for a culled plan from scene.counts_readback, so only once its frame has completed.
SceneStats sceneStats(const GpuScene& scene, const ScenePlan& plan);
// The visibility word of every item of a culled plan's last frame, batch after batch (tests).
Result<std::vector<uint32_t>> readSceneFlags(Device& device, const GpuScene& scene, const ScenePlan& plan);

// What a headless scene render needs beyond the Engine.
struct SceneRenderer {
  std::unique_ptr<CullPipeline> cull;
  std::unique_ptr<ScenePipelines> pipelines;
};
Result<std::unique_ptr<SceneRenderer>> createSceneRenderer(Engine& engine);
// One frame of `scene` from `camera` into `target` (plan, cull, draw, wait), its figures in `stats`. With
// gpu::kCullOcclusion in options.cull_flags the frame is tested against the depth of the frame before it drawn
// the same way (none for the first) and leaves its own depth for the next; without, that depth is forgotten.
// ErrorCode::BadUsage for a texture mode.
Status submitSceneFrame(Engine& engine, SceneRenderer& renderer, GpuScene& scene, RenderTarget& target,
                        const Camera& camera, RenderMode mode, const SceneViewOptions& options,
                        SceneStats* stats = nullptr, ScenePlan* plan_out = nullptr);
// submitSceneFrame, then the picture (readRenderTarget).
Result<RenderedImage> renderSceneFrame(Engine& engine, SceneRenderer& renderer, GpuScene& scene, RenderTarget& target,
                                       const Camera& camera, RenderMode mode, const SceneViewOptions& options,
                                       SceneStats* stats = nullptr, ScenePlan* plan_out = nullptr);

// The distance from `eye` to the nearest instance's world box (0 from inside one).
double nearestInstanceDistance(const GpuScene& scene, const Vec3& eye);
// A camera at `eye` looking at `target` with `up` and a vertical field of view of fov_deg, its far plane beyond
// `bounds`, its near plane as far as cuts nothing: the depth in the view's corner of `nearest` (the distance to the
// nearest geometry, e.g. nearestInstanceDistance) or of `bounds`' sphere, less 1%, at least 1e-4 of far (depth
// precision falls with near / far).
Camera lookAtCamera(const Vec3& eye, const Vec3& target, const Vec3& up, double fov_deg, double aspect,
                    const Box3& bounds, double nearest = 0);

}  // namespace mcgim
