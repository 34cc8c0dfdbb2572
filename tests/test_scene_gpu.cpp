// Tiles, GPU culling and scenes on lavapipe, validation on: the tiles partition the triangles and bound them,
// culling changes no pixel and keeps exactly the CPU reference's tiles, frames are deterministic.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <set>

#include "gpu_fixture.h"
#include "gpu_scene.h"
#include "mcgim_file.h"
#include "reconstruct.h"
#include "synthetic.h"

namespace mcgim {
namespace {

using test::GpuTest;

GeometryImage spot() {
  auto image = readMcgim(std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr");
  EXPECT_TRUE(image) << image.error().message;
  return image ? *image : GeometryImage{};
}

class SceneGpu : public GpuTest {
 protected:
  static void SetUpTestSuite() {
    GpuTest::SetUpTestSuite();
    if (!engine_) return;
    auto r = createSceneRenderer(*engine_);
    if (r) renderer_ = std::move(*r).release();
  }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
    GpuTest::TearDownTestSuite();
  }
  void SetUp() override {
    GpuTest::SetUp();
    ASSERT_NE(renderer_, nullptr);
  }

  // The tiles of `image`, expanded and tiled with its own orientation.
  std::unique_ptr<GpuTiles> tilesOf(const GeometryImage& image, std::unique_ptr<GpuMcgim>* keep) {
    UploadOptions o;
    o.compact = false;
    auto m = uploadMcgim(device(), *engine_->expand, image, o);
    EXPECT_TRUE(m);
    if (!m) return nullptr;
    EXPECT_TRUE(expand(device(), *engine_->expand, **m));
    auto tiles = buildTiles(device(), *renderer_->cull, **m, surfaceOrientation(image));
    EXPECT_TRUE(tiles) << (tiles ? "" : tiles.error().message);
    *keep = std::move(*m);
    return tiles ? std::move(*tiles) : nullptr;
  }

  // columns × rows instances of the chain `levels`, 1.5 bounding-box diagonals apart in the xz plane, centred at
  // the origin.
  std::unique_ptr<GpuScene> gridOf(const GeometryImage& image, int columns, int rows) {
    return gridOf(std::vector<GeometryImage>{image}, columns, rows);
  }
  std::unique_ptr<GpuScene> gridOf(const std::vector<GeometryImage>& levels, int columns, int rows) {
    const GeometryImage& image = levels[0];
    const Box3 b = definedBounds(image);
    const double step = 1.5 * b.diagonal();
    std::vector<SceneInstanceDesc> instances;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) {
        SceneInstanceDesc d;
        const Vec3 t = Vec3{(c - 0.5 * (columns - 1)) * step, 0, (r - 0.5 * (rows - 1)) * step} - b.center();
        d.transform.translation_scale = {float(t.x), float(t.y), float(t.z), 1.0f};
        instances.push_back(d);
      }
    auto scene = uploadScene(*engine_->device, *engine_->expand, *renderer_->cull, {levels}, instances);
    EXPECT_TRUE(scene) << (scene ? "" : scene.error().message);
    return scene ? std::move(*scene) : nullptr;
  }

  RenderedImage frame(GpuScene& scene, const Camera& camera, bool cull, SceneStats* stats = nullptr,
                      ScenePlan* plan = nullptr, RenderMode mode = RenderMode::Shaded,
                      uint32_t flags = gpu::kCullFrustum | gpu::kCullCone | gpu::kCullFaces,
                      bool indirect_count = true) {
    auto target = createRenderTarget(device(), 320, 240);
    EXPECT_TRUE(target);
    SceneViewOptions o;
    o.cull = cull;
    o.cull_flags = flags;
    o.indirect_count = indirect_count;
    o.viewport_height = 240;
    auto image = renderSceneFrame(*engine_, *renderer_, scene, **target, camera, mode, o, stats, plan);
    EXPECT_TRUE(image) << (image ? "" : image.error().message);
    return image ? *image : RenderedImage{};
  }

  static inline SceneRenderer* renderer_ = nullptr;
};

// A camera in the middle of a grid of `scene`, at the instances' height, looking along +x.
Camera insideCamera(const GpuScene& scene) {
  const Vec3 c = scene.bounds.center();
  const Vec3 eye{c.x + 0.05 * scene.bounds.extent().x, c.y, c.z + 0.02 * scene.bounds.extent().z};
  return lookAtCamera(eye, eye + Vec3{1, 0, 0.2}, {0, 1, 0}, 60, 320.0 / 240.0, scene.bounds);
}

TEST_F(SceneGpu, TilesHoldEveryTriangleOnceAndBoundIt) {
  const GeometryImage image = spot();
  std::unique_ptr<GpuMcgim> mcgim;
  auto tiles = tilesOf(image, &mcgim);
  ASSERT_TRUE(tiles);
  const Reconstruction r = reconstruct(image);
  ASSERT_EQ(tiles->index_count, 3 * r.triangles.size());
  std::vector<uint32_t> tiled(tiles->index_count);
  ASSERT_TRUE(readBuffer(device(), tiles->indices, tiled.data(), tiled.size() * 4));
  std::multiset<std::array<uint32_t, 3>> expected, actual;
  for (const Face& f : r.triangles) expected.insert({f[0], f[1], f[2]});
  uint32_t next = 0;
  for (size_t t = 0; t < tiles->tiles.size(); ++t) {
    const gpu::GpuTile& tile = tiles->tiles[t];
    ASSERT_EQ(tile.first_index, next) << "tiles are packed in grid order";
    ASSERT_GT(tile.index_count, 0u);
    next += tile.index_count;
    const glm::vec3 centre(tile.sphere.x, tile.sphere.y, tile.sphere.z), axis(tile.cone.x, tile.cone.y, tile.cone.z);
    for (uint32_t i = tile.first_index; i < tile.first_index + tile.index_count; i += 3) {
      actual.insert({tiled[i], tiled[i + 1], tiled[i + 2]});
      glm::vec3 p[3];
      for (int k = 0; k < 3; ++k) {
        const Float3& s = image.position[tiled[i + k]];
        p[k] = glm::vec3(s[0], s[1], s[2]);
        EXPECT_LE(glm::length(p[k] - centre), tile.sphere.w) << "tile " << t;
        const int x = int(tiled[i + k] % uint32_t(image.width)) / MCGIM_TILE_QUADS;
        const int y = int(tiled[i + k] / uint32_t(image.width)) / MCGIM_TILE_QUADS;
        EXPECT_LE(std::abs(x - int(tiles->grid_tile[t] % tiles->tiles_x)), 1);
        EXPECT_LE(std::abs(y - int(tiles->grid_tile[t] / tiles->tiles_x)), 1);
      }
      const glm::vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
      if (tile.cone.w != gpu::kNoCone && glm::length(n) > 0) {
        EXPECT_GE(glm::dot(glm::normalize(n) * surfaceOrientation(image), axis), tile.cone.w) << "tile " << t;
      }
    }
  }
  EXPECT_EQ(actual, expected);
}

TEST_F(SceneGpu, TheOutsideOfClosedSurfacesIsKnownAndOpenOnesHaveNone) {
  EXPECT_NE(surfaceOrientation(spot()), 0.0f);
  EXPECT_NE(surfaceOrientation(syntheticTorus(12, 12, 2)), 0.0f);
  EXPECT_EQ(surfaceOrientation(syntheticHeightField(16)), 0.0f);
}

TEST_F(SceneGpu, TilesAreDeterministic) {
  const GeometryImage image = spot();
  std::unique_ptr<GpuMcgim> m1, m2;
  auto a = tilesOf(image, &m1), b = tilesOf(image, &m2);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->tiles.size(), b->tiles.size());
  EXPECT_EQ(0, std::memcmp(a->tiles.data(), b->tiles.data(), a->tiles.size() * sizeof(gpu::GpuTile)));
}

// Tiles culled by the frustum and the cone change no pixel at all; the rasterizer's face culling on top changes at
// most 0.05% of them (silhouette pixels where a back face tied the front face's depth).
TEST_F(SceneGpu, CullingChangesNoPixelAndDropsTiles) {
  auto scene = gridOf(spot(), 4, 4);
  ASSERT_TRUE(scene);
  const Camera inside = insideCamera(*scene);
  const Camera outside = frameBox(scene->bounds, 320.0 / 240.0, {});
  for (const Camera& camera : {inside, outside}) {
    for (RenderMode mode : {RenderMode::Shaded, RenderMode::Wireframe}) {
      SceneStats culled, all;
      const RenderedImage on = frame(*scene, camera, true, &culled, nullptr, mode, gpu::kCullFrustum | gpu::kCullCone);
      const RenderedImage faces = frame(*scene, camera, true, nullptr, nullptr, mode);
      const RenderedImage off = frame(*scene, camera, false, &all, nullptr, mode);
      const ImageDiff d = diffImages(on, off, 0);
      EXPECT_EQ(d.differing, 0u) << renderModeName(mode) << ": max difference " << d.max_difference;
      EXPECT_LE(diffImages(faces, off, 0).fraction, 0.0005) << renderModeName(mode);
      EXPECT_EQ(all.tiles_drawn, all.tiles);
      EXPECT_LT(culled.tiles_drawn, culled.tiles) << "some tiles face away or are off screen";
      EXPECT_GT(culled.tiles_drawn, 0u);
      EXPECT_LE(culled.draws, culled.tiles_drawn);
    }
  }
}

TEST_F(SceneGpu, SurvivingTilesEqualTheCpuReferenceCull) {
  auto scene = gridOf(spot(), 3, 3);
  ASSERT_TRUE(scene);
  for (const Camera& camera : {insideCamera(*scene), frameBox(scene->bounds, 320.0 / 240.0, {})}) {
    ScenePlan plan;
    SceneStats stats;
    frame(*scene, camera, true, &stats, &plan);
    auto flags = readSceneFlags(device(), *scene, plan);
    ASSERT_TRUE(flags);
    size_t k = 0, survivors = 0;
    for (const SceneBatch& b : plan.batches) {
      const GpuTiles& tiles = *scene->assets[b.asset].tiles[b.level];
      for (uint32_t j = 0; j < b.instance_count; ++j) {
        const uint32_t entry = plan.lists[b.list_offset + j];
        const gpu::GpuInstance& instance = scene->instances[entry & ~gpu::kListConeAllowed].transform;
        for (const gpu::GpuTile& tile : tiles.tiles) {
          const bool expected = cullItem(tile, instance, (entry & gpu::kListConeAllowed) != 0, camera.view_proj,
                                         camera.eye, plan.cull_flags);
          EXPECT_EQ((*flags)[k] != 0, expected) << "item " << k;
          survivors += expected;
          ++k;
        }
      }
    }
    EXPECT_EQ(k, stats.tiles);
    EXPECT_EQ(survivors, stats.tiles_drawn);
  }
}

TEST_F(SceneGpu, InstancesBehindTheCameraDrawNothing) {
  auto scene = gridOf(spot(), 3, 2);
  ASSERT_TRUE(scene);
  const Box3& b = scene->bounds;
  const Vec3 eye = b.center() + Vec3{0, 0, b.diagonal()};
  const Camera away = lookAtCamera(eye, eye + Vec3{0, 0, 1}, {0, 1, 0}, 40, 320.0 / 240.0, b);
  SceneStats stats;
  const RenderedImage culled = frame(*scene, away, true, &stats);
  EXPECT_EQ(stats.tiles_drawn, 0u);
  EXPECT_EQ(stats.draws, 0u);
  const RenderedImage unculled = frame(*scene, away, false);
  EXPECT_EQ(diffImages(culled, unculled, 0).differing, 0u);
  for (size_t i = 4; i < culled.rgba.size(); i += 4)
    ASSERT_TRUE(std::equal(culled.rgba.begin(), culled.rgba.begin() + 4, culled.rgba.begin() + i)) << "pixel " << i / 4;
}

TEST_F(SceneGpu, OnlyTheInstanceOnScreenKeepsTiles) {
  auto scene = gridOf(spot(), 5, 1);
  ASSERT_TRUE(scene);
  const Box3& one = scene->instance_bounds[2];
  const Camera camera = frameBox(one, 320.0 / 240.0, {0, 0, 60, 1.0, UpAxis::PosY});  // looks along −z at it
  ScenePlan plan;
  SceneStats stats;
  frame(*scene, camera, true, &stats, &plan);
  auto flags = readSceneFlags(device(), *scene, plan);
  ASSERT_TRUE(flags);
  ASSERT_EQ(plan.batches.size(), 1u);
  const uint32_t tiles = plan.batches[0].tile_count;
  for (size_t k = 0; k < flags->size(); ++k)
    if ((*flags)[k]) {
      EXPECT_EQ(plan.lists[k / tiles] & ~gpu::kListConeAllowed, 2u) << "item " << k;
    }
  EXPECT_GT(stats.tiles_drawn, 0u);
}

TEST_F(SceneGpu, FramesAreDeterministic) {
  auto scene = gridOf(spot(), 3, 3);
  ASSERT_TRUE(scene);
  const Camera camera = insideCamera(*scene);
  SceneStats s1, s2;
  ScenePlan plan;
  const RenderedImage a = frame(*scene, camera, true, &s1, &plan);
  std::vector<gpu::DrawIndexedIndirect> first(s1.draws), second(s1.draws);
  ASSERT_TRUE(readBuffer(device(), scene->commands, first.data(), first.size() * sizeof(first[0])));
  const RenderedImage b = frame(*scene, camera, true, &s2);
  ASSERT_TRUE(readBuffer(device(), scene->commands, second.data(), second.size() * sizeof(second[0])));
  EXPECT_EQ(a.rgba, b.rgba);
  EXPECT_EQ(s1.draws, s2.draws);
  EXPECT_EQ(0, std::memcmp(first.data(), second.data(), first.size() * sizeof(first[0])));
}

TEST_F(SceneGpu, TheFallbackWithoutADrawCountDrawsTheSameImage) {
  auto scene = gridOf(spot(), 3, 3);
  ASSERT_TRUE(scene);
  const Camera camera = insideCamera(*scene);
  const uint32_t all = gpu::kCullFrustum | gpu::kCullCone | gpu::kCullFaces;
  const RenderedImage counted = frame(*scene, camera, true, nullptr, nullptr, RenderMode::Shaded, all, true);
  const RenderedImage zero_filled = frame(*scene, camera, true, nullptr, nullptr, RenderMode::Shaded, all, false);
  EXPECT_EQ(counted.rgba, zero_filled.rgba);
}

// An open surface has no known outside: nothing is dropped for facing away, and culling changes no pixel even
// with every test on.
TEST_F(SceneGpu, OpenSurfacesAreCulledOnlyByTheFrustum) {
  auto scene = gridOf(syntheticHeightField(48), 3, 3);
  ASSERT_TRUE(scene);
  EXPECT_EQ(scene->assets[0].orientation, 0.0f);
  for (const gpu::GpuTile& tile : scene->assets[0].tiles[0]->tiles) EXPECT_EQ(tile.cone.w, gpu::kNoCone);
  for (const Camera& camera : {insideCamera(*scene), frameBox(scene->bounds, 320.0 / 240.0, {})}) {
    ScenePlan plan;
    const RenderedImage on = frame(*scene, camera, true, nullptr, &plan);
    const RenderedImage off = frame(*scene, camera, false);
    EXPECT_EQ(diffImages(on, off, 0).differing, 0u);
    for (const SceneBatch& b : plan.batches) EXPECT_FALSE(b.cone);
  }
}

// With levels of detail each instance is drawn at its own level: the near ones finer than the far ones.
TEST_F(SceneGpu, EachInstanceIsDrawnAtTheLevelItsDistanceAllows) {
  std::vector<GeometryImage> chain = {syntheticSphere(24), syntheticSphere(6)};
  chain[0].error = SourceError{1e-4, 1e-4, 1000};
  chain[1].error = SourceError{0.02, 0.02, 1000};
  auto scene = gridOf(chain, 8, 1);
  ASSERT_TRUE(scene);
  const Box3& first = scene->instance_bounds[0];
  const Vec3 eye = first.center() + Vec3{-2 * first.diagonal(), 0, 0};  // beyond instance 0, looking along the row
  const Camera camera = lookAtCamera(eye, eye + Vec3{1, 0, 0}, {0, 1, 0}, 40, 320.0 / 240.0, scene->bounds);
  SceneViewOptions o;
  o.level = kAutoLevel;
  o.viewport_height = 240;
  const ScenePlan plan = planSceneFrame(*scene, camera, o);
  ASSERT_EQ(plan.levels.size(), 8u);
  EXPECT_EQ(plan.levels.front(), 0u);
  EXPECT_EQ(plan.levels.back(), 1u);
  EXPECT_TRUE(std::is_sorted(plan.levels.begin(), plan.levels.end()));
  SceneStats stats;
  const RenderedImage image = frame(*scene, camera, true, &stats);
  EXPECT_GT(stats.tiles_drawn, 0u);
}

// Seen along a row, the first instance hides most of those behind it: against the depth of a first frame from the
// same view the hidden tiles go, and no pixel changes (a tile is dropped only when all of it is behind that
// depth).
TEST_F(SceneGpu, OcclusionDropsHiddenTilesAndChangesNoPixel) {
  auto scene = gridOf(spot(), 1, 6);
  ASSERT_TRUE(scene);
  const Box3& first = scene->instance_bounds[0];
  const Vec3 eye = first.center() + Vec3{0, 0, -1.5 * first.diagonal()};  // before instance 0, looking along +z
  const Camera camera = lookAtCamera(eye, eye + Vec3{0, 0, 1}, {0, 1, 0}, 40, 320.0 / 240.0, scene->bounds,
                                     nearestInstanceDistance(*scene, eye));
  const uint32_t tiles_only = gpu::kCullFrustum | gpu::kCullCone;
  SceneStats without, occluded, again;
  const RenderedImage off = frame(*scene, camera, false);
  const RenderedImage plain = frame(*scene, camera, true, &without, nullptr, RenderMode::Shaded, tiles_only);
  auto target = createRenderTarget(device(), 320, 240);
  ASSERT_TRUE(target);
  SceneViewOptions o;
  o.cull_flags = tiles_only | gpu::kCullOcclusion;
  o.viewport_height = 240;
  ASSERT_TRUE(submitSceneFrame(*engine_, *renderer_, *scene, **target, camera, RenderMode::Shaded, o));
  auto second = renderSceneFrame(*engine_, *renderer_, *scene, **target, camera, RenderMode::Shaded, o, &occluded);
  ASSERT_TRUE(second);
  EXPECT_LT(occluded.tiles_drawn, without.tiles_drawn) << "the instances behind the first are hidden";
  EXPECT_GT(occluded.tiles_drawn, 0u);
  EXPECT_EQ(diffImages(*second, off, 0).differing, 0u);
  EXPECT_EQ(diffImages(plain, off, 0).differing, 0u);
  auto third = renderSceneFrame(*engine_, *renderer_, *scene, **target, camera, RenderMode::Shaded, o, &again);
  ASSERT_TRUE(third);
  EXPECT_EQ(again.tiles_drawn, occluded.tiles_drawn) << "the same view gives the same survivors";
  EXPECT_EQ(third->rgba, second->rgba);
}

// Copies mip `level` of `image` (aspect `aspect`, in `layout`, w × h texels of 4 bytes) to host floats.
std::vector<float> readImageLevel(Device& device, const Image& image, VkImageAspectFlags aspect, VkImageLayout layout,
                                  uint32_t level, uint32_t w, uint32_t h) {
  auto buffer = createBuffer(device, VkDeviceSize(w) * h * 4,
                             VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Readback);
  EXPECT_TRUE(buffer);
  if (!buffer) return {};
  EXPECT_TRUE(submitAndWait(device, [&](VkCommandBuffer cmd) {
    const VkImageLayout copy = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    transitionImage(cmd, image, layout, copy, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT,
                    VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {aspect, level, 0, 1};
    region.imageExtent = {w, h, 1};
    vkCmdCopyImageToBuffer(cmd, image.image, copy, buffer->buffer, 1, &region);
    transitionImage(cmd, image, copy, layout, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT,
                    VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_READ_BIT);
  }));
  std::vector<float> out(size_t(w) * h);
  EXPECT_TRUE(readBuffer(device, *buffer, out.data(), out.size() * 4));
  return out;
}

// Texel x of pyramid level k holds the farthest depth of the pixels [x · 2^(k+1), (x + 1) · 2^(k+1)), the last one
// of a row or column also the pixels left over, for odd and even sizes.
TEST_F(SceneGpu, TheDepthPyramidHoldsTheFarthestDepthOfThePixelsEachTexelCovers) {
  auto scene = gridOf(spot(), 3, 3);
  ASSERT_TRUE(scene);
  for (auto [w, h] : {std::pair{320u, 240u}, std::pair{333u, 197u}}) {
    auto target = createRenderTarget(device(), w, h);
    ASSERT_TRUE(target);
    SceneViewOptions o;
    o.cull_flags |= gpu::kCullOcclusion;
    const Camera camera = insideCamera(*scene);
    ASSERT_TRUE(submitSceneFrame(*engine_, *renderer_, *scene, **target, camera, RenderMode::Shaded, o));
    const std::vector<float> depth = readImageLevel(device(), (*target)->depth, VK_IMAGE_ASPECT_DEPTH_BIT,
                                                    VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, 0, w, h);
    const DepthPyramid& p = *scene->pyramid;
    for (uint32_t k = 0; k < p.image.levels; ++k) {
      const uint32_t lw = std::max(1u, p.image.width >> k), lh = std::max(1u, p.image.height >> k);
      const std::vector<float> level =
          readImageLevel(device(), p.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_GENERAL, k, lw, lh);
      std::vector<float> expected(level.size(), 0.0f);
      for (uint32_t y = 0; y < h; ++y)
        for (uint32_t x = 0; x < w; ++x) {
          const uint32_t tx = std::min(x >> (k + 1), lw - 1), ty = std::min(y >> (k + 1), lh - 1);
          float& e = expected[size_t(ty) * lw + tx];
          e = std::max(e, depth[size_t(y) * w + x]);
        }
      ASSERT_EQ(level, expected) << w << "x" << h << " level " << k;
    }
  }
}

// The pyramid of `scene` read back (after a frame with occlusion).
HostPyramid readPyramid(Device& device, const GpuScene& scene) {
  HostPyramid hp;
  std::memcpy(&hp.view, scene.pyramid->view.mapped, sizeof(hp.view));
  const DepthPyramid& p = *scene.pyramid;
  for (uint32_t k = 0; k < p.image.levels; ++k) {
    const uint32_t lw = std::max(1u, p.image.width >> k), lh = std::max(1u, p.image.height >> k);
    hp.levels.push_back(readImageLevel(device, p.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_GENERAL, k, lw, lh));
    hp.sizes.push_back({lw, lh});
  }
  return hp;
}

// Three instances one behind the other at 1280×720: against the first frame's depth pyramid the GPU keeps exactly
// the tiles the CPU reference keeps, some are dropped, and no tile with a vertex in front of the depth is.
TEST_F(SceneGpu, OcclusionKeepsExactlyTheCpuReferencesTilesAndNoneInFront) {
  const GeometryImage image = spot();
  std::vector<SceneInstanceDesc> instances(3);
  for (int k = 0; k < 3; ++k) instances[k].transform.translation_scale = {0, 1.2f * float(k), 0, 1};
  auto uploaded = uploadScene(device(), *engine_->expand, *renderer_->cull, {{image}}, instances);
  ASSERT_TRUE(uploaded);
  GpuScene& scene = **uploaded;
  const uint32_t w = 1280, h = 720;
  const Vec3 eye{0, -2, 0.1};
  const Camera camera =
      lookAtCamera(eye, {0, 1, 0.1}, {0, 0, 1}, 50, double(w) / h, scene.bounds, nearestInstanceDistance(scene, eye));
  auto target = createRenderTarget(device(), w, h);
  ASSERT_TRUE(target);
  SceneViewOptions o;
  o.cull_flags |= gpu::kCullOcclusion;
  ASSERT_TRUE(submitSceneFrame(*engine_, *renderer_, scene, **target, camera, RenderMode::Shaded, o));
  const HostPyramid pyramid = readPyramid(device(), scene);
  const std::vector<float> depth = readImageLevel(device(), (*target)->depth, VK_IMAGE_ASPECT_DEPTH_BIT,
                                                  VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, 0, w, h);
  ScenePlan plan;
  SceneStats stats;
  ASSERT_TRUE(submitSceneFrame(*engine_, *renderer_, scene, **target, camera, RenderMode::Shaded, o, &stats, &plan));
  auto flags = readSceneFlags(device(), scene, plan);
  ASSERT_TRUE(flags);
  size_t item = 0, occluded = 0;
  for (const SceneBatch& b : plan.batches) {
    const GpuTiles& tiles = *scene.assets[b.asset].tiles[b.level];
    std::vector<uint32_t> indices(tiles.index_count);
    ASSERT_TRUE(readBuffer(device(), tiles.indices, indices.data(), indices.size() * 4));
    for (uint32_t j = 0; j < b.instance_count; ++j) {
      const uint32_t entry = plan.lists[b.list_offset + j];
      const bool cone = (entry & gpu::kListConeAllowed) != 0;
      const gpu::GpuInstance& instance = scene.instances[entry & ~gpu::kListConeAllowed].transform;
      const glm::vec3 t(instance.translation_scale.x, instance.translation_scale.y, instance.translation_scale.z);
      for (const gpu::GpuTile& tile : tiles.tiles) {
        const bool visible = (*flags)[item++] != 0;
        EXPECT_EQ(visible, cullItem(tile, instance, cone, camera.view_proj, camera.eye, plan.cull_flags, &pyramid));
        if (visible ||
            !cullItem(tile, instance, cone, camera.view_proj, camera.eye, plan.cull_flags & ~gpu::kCullOcclusion))
          continue;
        ++occluded;
        for (uint32_t i = tile.first_index; i < tile.first_index + tile.index_count; ++i) {
          const Float3& s = image.position[indices[i]];
          const glm::vec4 clip = camera.view_proj * glm::vec4(glm::vec3(s[0], s[1], s[2]) + t, 1.0f);
          const glm::vec3 ndc = glm::vec3(clip) / clip.w;
          const int px = int((ndc.x * 0.5f + 0.5f) * float(w)), py = int((ndc.y * 0.5f + 0.5f) * float(h));
          if (px >= 0 && py >= 0 && px < int(w) && py < int(h)) {
            EXPECT_GE(ndc.z, depth[size_t(py) * w + size_t(px)] - 1e-6f) << "a vertex of occluded item " << item - 1;
          }
        }
      }
    }
  }
  EXPECT_GT(occluded, 0u);
  EXPECT_EQ(item, stats.tiles);
}

}  // namespace
}  // namespace mcgim
