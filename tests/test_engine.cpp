// Engine tests, headless on lavapipe (forced below): GPU expansion against the CPU §3 reconstruction, zero
// validation messages in every test, pixel-diff against tests/golden/*.png, determinism, and the GPU-free logic
// (device choice, band planning, seam flags, camera framing).
//
// Re-blessing goldens: MCGIM_BLESS=1 ./build-X/tests/test_engine --gtest_filter='*Golden*'  writes the
// current images into tests/golden/ (review them before committing). On a mismatch the actual image and
// a diff image go to <build>/tests/output/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "engine_bench.h"
#include "expand.h"
#include "gpu_fixture.h"
#include "lod.h"
#include "mcgim_file.h"
#include "mcz.h"
#include "reconstruct.h"
#include "renderer.h"
#include "synthetic.h"

namespace mcgim {
namespace {

// ---------------------------------------------------------------------------------------------------------
// GPU-free logic

DeviceCandidate candidate(std::string name, VkPhysicalDeviceType type, bool usable = true) {
  DeviceCandidate c;
  c.name = std::move(name);
  c.type = type;
  c.api_version = VK_MAKE_API_VERSION(0, 1, 3, 0);
  c.has_graphics_compute_queue = true;
  c.has_required_features = usable;
  return c;
}

TEST(DeviceChoice, PrefersDiscreteThenIntegratedThenCpu) {
  std::vector<DeviceCandidate> c = {candidate("llvmpipe", VK_PHYSICAL_DEVICE_TYPE_CPU),
                                    candidate("Intel UHD", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU),
                                    candidate("NVIDIA H100", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU)};
  ASSERT_TRUE(chooseDevice(c, ""));
  EXPECT_EQ(*chooseDevice(c, ""), 2u);
  c.pop_back();
  EXPECT_EQ(*chooseDevice(c, ""), 1u);
  c.pop_back();
  EXPECT_EQ(*chooseDevice(c, ""), 0u);
}

TEST(DeviceChoice, NameSelectsAndRejectionsAreExplained) {
  std::vector<DeviceCandidate> c = {candidate("llvmpipe (LLVM 15)", VK_PHYSICAL_DEVICE_TYPE_CPU),
                                    candidate("Old GPU", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, false)};
  c[1].api_version = VK_MAKE_API_VERSION(0, 1, 1, 0);
  Result<size_t> by_name = chooseDevice(c, "LLVMPIPE");
  ASSERT_TRUE(by_name);
  EXPECT_EQ(*by_name, 0u);
  EXPECT_EQ(*chooseDevice(c, ""), 0u);  // the discrete one is unusable
  Result<size_t> none = chooseDevice(c, "radeon");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::Vulkan);
  EXPECT_NE(none.error().message.find("radeon"), std::string::npos);
  EXPECT_NE(none.error().message.find("Old GPU: Vulkan 1.1 < 1.3"), std::string::npos);
  EXPECT_NE(none.error().message.find("llvmpipe (LLVM 15): name does not match"), std::string::npos);
  EXPECT_FALSE(chooseDevice({}, ""));
  std::vector<DeviceCandidate> windowed = {candidate("GPU A", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
                                           candidate("GPU B", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU)};
  windowed[0].can_present = false;
  EXPECT_EQ(*chooseDevice(windowed, ""), 1u);
  windowed[1].can_present = false;
  Result<size_t> headless_only = chooseDevice(windowed, "");
  ASSERT_FALSE(headless_only);
  EXPECT_NE(headless_only.error().message.find("GPU A: cannot present"), std::string::npos);
}

TEST(ExpandBands, CoverAllRowsWithinRangeAndAlignment) {
  for (uint32_t width : {1u, 2u, 7u, 33u, 100u})
    for (uint32_t height : {1u, 2u, 9u, 64u})
      for (VkDeviceSize range : {VkDeviceSize(4096), VkDeviceSize(20000), VkDeviceSize(1) << 27})
        for (VkDeviceSize align : {VkDeviceSize(4), VkDeviceSize(64), VkDeviceSize(256)}) {
          std::vector<ExpandBand> bands = planExpandBands(width, height, range, align);
          const VkDeviceSize vrow = VkDeviceSize(width) * sizeof(gpu::GpuVertex);
          if (vrow + align > range) {
            EXPECT_TRUE(bands.empty());
            continue;
          }
          ASSERT_FALSE(bands.empty());
          uint32_t next = 0;
          for (const ExpandBand& b : bands) {
            EXPECT_EQ(b.row_begin, next);
            EXPECT_GT(b.row_end, b.row_begin);
            next = b.row_end;
            EXPECT_EQ(b.vertex_offset % align, 0u);
            EXPECT_LE(b.vertex_range, range);
            EXPECT_EQ(b.vertex_offset + VkDeviceSize(b.vertex_base) * sizeof(gpu::GpuVertex),
                      VkDeviceSize(b.row_begin) * vrow);
            EXPECT_EQ(b.vertex_offset + b.vertex_range, VkDeviceSize(b.row_end) * vrow);
            EXPECT_EQ(b.index_offset % align, 0u);
            EXPECT_LE(b.index_range, range);
            uint32_t quad_end = std::min(b.row_end, height - 1);
            if (b.row_begin < quad_end) {
              const VkDeviceSize irow = VkDeviceSize(width - 1) * 6 * sizeof(uint32_t);
              EXPECT_EQ(b.index_offset + VkDeviceSize(b.index_base) * 4, VkDeviceSize(b.row_begin) * irow);
              EXPECT_EQ(b.index_offset + b.index_range, VkDeviceSize(quad_end) * irow);
            }
          }
          EXPECT_EQ(next, height);
        }
}

TEST(SeamFlags, MarkExactlySamplesSharingAPositionWithAnotherChart) {
  GeometryImage im = makeGeometryImage(4, 2);
  auto set = [&](int x, int y, Float3 p, uint32_t chart) {
    im.position[im.index(x, y)] = p;
    im.chart[im.index(x, y)] = chart;
  };
  set(0, 0, {0, 0, 0}, 0);
  set(1, 0, {1, 0, 0}, 0);
  set(2, 0, {1, 0, 0}, 1);  // unified with (1, 0), another chart
  set(3, 0, {2, 0, 0}, 1);
  set(0, 1, {0, 0, 0}, 0);  // same position, same chart: not a seam
  set(1, 1, {5, 0, 0}, 0);
  im.chart_count = 2;
  std::vector<uint32_t> f = seamFlags(im);
  std::vector<uint32_t> expected = {0, gpu::kVertexSeam, gpu::kVertexSeam, 0, 0, 0, 0, 0};
  EXPECT_EQ(f, expected);
}

TEST(Camera, FramesEveryCornerOfTheBoxInsideTheView) {
  Box3 box;
  box.add({-0.3, 0.1, 2.0});
  box.add({0.5, 0.2, 2.4});  // thin, off-centre: like the horse (diagonal ~1)
  for (double yaw : {-120.0, 0.0, 30.0, 200.0})
    for (double pitch : {-60.0, 0.0, 20.0, 89.0})
      for (double aspect : {0.5, 1.0, 16.0 / 9.0}) {
        CameraOptions o;
        o.yaw_deg = yaw;
        o.pitch_deg = pitch;
        Camera cam = frameBox(box, aspect, o);
        for (int k = 0; k < 8; ++k) {
          glm::vec4 p(float(k & 1 ? box.hi.x : box.lo.x), float(k & 2 ? box.hi.y : box.lo.y),
                      float(k & 4 ? box.hi.z : box.lo.z), 1.0f);
          glm::vec4 clip = cam.view_proj * p;
          ASSERT_GT(clip.w, 0.0f);
          glm::vec3 ndc = glm::vec3(clip) / clip.w;
          EXPECT_LE(std::abs(ndc.x), 1.0f) << yaw << " " << pitch << " " << aspect;
          EXPECT_LE(std::abs(ndc.y), 1.0f);
          EXPECT_GE(ndc.z, 0.0f);
          EXPECT_LE(ndc.z, 1.0f);
        }
      }
}

// CameraOptions::up: the up axis projects straight up on the screen (Vulkan clip y points down), yaw turns the eye
// about it at pitch 0, pitch 89 puts the eye nearly on it, and +Y is today's frame exactly.
TEST(Camera, TheUpAxisPointsUpOnTheScreenAndYawTurnsAboutIt) {
  constexpr double kPi = 3.14159265358979323846;
  Box3 box;
  box.add({-1, -2, 0.5});
  box.add({3, 1, 2});
  const Vec3 c = box.center();
  for (size_t k = 0; k < kUpAxisNames.size(); ++k) {
    const UpAxis up = UpAxis(k);
    EXPECT_EQ(parseUpAxis(kUpAxisNames[k]), up);
    const Vec3 u = upVector(up);
    EXPECT_DOUBLE_EQ(length(u), 1.0);
    for (double yaw : {0.0, 30.0, 90.0, 200.0}) {
      CameraOptions o;
      o.up = up;
      o.yaw_deg = yaw;
      o.pitch_deg = 0;
      const Camera cam = frameBox(box, 1.0, o);
      const glm::vec4 a = cam.view_proj * glm::vec4(float(c.x), float(c.y), float(c.z), 1.0f);
      const Vec3 top = c + u * 0.1;
      const glm::vec4 b = cam.view_proj * glm::vec4(float(top.x), float(top.y), float(top.z), 1.0f);
      EXPECT_NEAR(b.x / b.w, a.x / a.w, 1e-5) << kUpAxisNames[k] << " yaw " << yaw;
      EXPECT_LT(b.y / b.w, a.y / a.w - 0.01) << kUpAxisNames[k] << " yaw " << yaw;
      const Vec3 eye{cam.eye.x, cam.eye.y, cam.eye.z};
      EXPECT_NEAR(dot(normalize(eye - c), u), 0.0, 1e-6) << kUpAxisNames[k] << " yaw " << yaw;
    }
    EXPECT_NEAR(dot(orbitDirection(0, 0, up), orbitDirection(kPi / 2, 0, up)), 0.0, 1e-12);
    EXPECT_GT(dot(orbitDirection(0.3, 89 * kPi / 180, up), u), 0.999);
  }
  for (double yaw : {-1.0, 0.4, 2.0})
    for (double pitch : {-0.5, 0.0, 0.7}) {
      const Vec3 d = orbitDirection(yaw, pitch, UpAxis::PosY);
      EXPECT_EQ(d.x, std::cos(pitch) * std::sin(yaw));
      EXPECT_EQ(d.y, std::sin(pitch));
      EXPECT_EQ(d.z, std::cos(pitch) * std::cos(yaw));
    }
  EXPECT_FALSE(parseUpAxis("+w"));
  EXPECT_EQ(parseUpAxis("Z"), UpAxis::PosZ);
  EXPECT_EQ(parseUpOption("up").error().code, ErrorCode::BadUsage);
}

TEST(Lod, ProjectedPixelsFollowThePerspectiveScale) {
  const double fov = 40 * 3.14159265358979323846 / 180;
  EXPECT_NEAR(projectedPixels(0.01, 1.0, fov, 768), 0.01 * 768 / (2 * std::tan(fov / 2)), 1e-9);
  EXPECT_NEAR(projectedPixels(0.01, 2.0, fov, 768), 0.5 * projectedPixels(0.01, 1.0, fov, 768), 1e-12);
  EXPECT_TRUE(std::isinf(projectedPixels(0.01, 0.0, fov, 768)));
  Box3 box;
  box.add({-1, -1, -1});
  box.add({1, 1, 1});
  EXPECT_NEAR(distanceToBounds({0, 0, 10}, box), 10 - std::sqrt(3.0), 1e-12);
  EXPECT_EQ(distanceToBounds({0.5, 0, 0}, box), 0.0);
}

TEST(Lod, TheCoarsestLevelWithinThePixelErrorIsChosen) {
  const double fov = 0.7;
  const std::vector<double> errors = {0.001, 0.004, 0.016, 0.064};
  // At distance d, level k projects to errors[k] * 100 / (2 tan(0.35) d) pixels.
  const double scale = 100 / (2 * std::tan(0.35));
  for (size_t want = 0; want < errors.size(); ++want) {
    const double d = errors[want] * scale * 1.0001;  // level `want` just within 1 pixel
    EXPECT_EQ(chooseLevel(errors, d, fov, 100, 1.0), want) << d;
  }
  EXPECT_EQ(chooseLevel(errors, 0.0, fov, 100, 1.0), 0u);   // from inside: the finest
  EXPECT_EQ(chooseLevel(errors, 1e-9, fov, 100, 1.0), 0u);  // even level 0 is too coarse: still level 0
  EXPECT_EQ(chooseLevel({0.0}, 5.0, fov, 100, 1.0), 0u);
}

TEST(Lod, TheLevelIsNeverFinerFartherAway) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> errors(1 + rng() % 6);
    for (double& e : errors) e = std::pow(10.0, -4 + 3 * u(rng));                 // any order, not only growing
    if (trial % 5 == 0) errors.back() = std::numeric_limits<double>::infinity();  // a level without an error
    const double pixel_error = 0.25 + 4 * u(rng);
    size_t previous = 0;
    for (double d = 1e-3; d < 1e3; d *= 1.1) {
      const size_t level = chooseLevel(errors, d, 0.7, 720, pixel_error);
      ASSERT_GE(level, previous) << "trial " << trial << " distance " << d;
      EXPECT_TRUE(level == 0 || projectedPixels(errors[level], d, 0.7, 720) <= pixel_error);
      previous = level;
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Test MCGIMs beyond synthetic.h: exact diagonal ties, near-ties that FMA contraction would flip, random holes.

GeometryImage flatGrid(int n) {  // every 4-defined quad is a square: |a−c|² == |b−d|² exactly (tie rule)
  GeometryImage im = makeGeometryImage(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      im.position[im.index(x, y)] = {float(x) * 0.125f, float(y) * 0.125f, 0.0f};
      im.chart[im.index(x, y)] = 0;
    }
  im.chart_count = 1;
  im.source = "flat grid";
  return im;
}

// Positions with long mantissas on a near-square grid with random holes: the two diagonals differ in the last
// bits, so contracted (fused) arithmetic would choose differently on some quads.
GeometryImage nearTieGrid(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-1e-6f, 1e-6f);
  std::uniform_int_distribution<int> hole(0, 9);
  GeometryImage im = makeGeometryImage(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      size_t i = im.index(x, y);
      if (hole(rng) == 0) continue;
      im.position[i] = {0.1f * float(x) + 0.3333333f + jitter(rng), 0.1f * float(y) + 0.7777777f + jitter(rng),
                        0.05f * std::sin(0.3f * float(x)) + jitter(rng)};
      im.chart[i] = uint32_t((x / 5 + y / 7) % 3);
    }
  im.chart_count = 3;
  im.source = "near-tie grid";
  return im;
}

// Isolated 2×2 blocks whose two diagonals have equal length in exact arithmetic: after rounding to float the
// choice hangs on the last bits, so fused multiply-adds decide differently on a fraction of the quads.
GeometryImage equalDiagonalQuads(int blocks, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto unit = [&] {
    for (;;) {
      Vec3 v{u(rng), u(rng), u(rng)};
      if (length(v) > 0.1 && length(v) < 1) return normalize(v);
    }
  };
  GeometryImage im = makeGeometryImage(2 * blocks, 2 * blocks);
  auto put = [&](int x, int y, Vec3 p) {
    im.position[im.index(x, y)] = {float(p.x), float(p.y), float(p.z)};
    im.chart[im.index(x, y)] = 0;
  };
  for (int j = 0; j < blocks; ++j)
    for (int i = 0; i < blocks; ++i) {
      Vec3 origin{3.0 * i, 3.0 * j, 0.0};
      double len = 0.5 + 0.5 * std::abs(u(rng));
      Vec3 a = origin + Vec3{u(rng), u(rng), u(rng)} * 0.2;
      Vec3 b = origin + Vec3{1.0, 0.0, 0.0} + Vec3{u(rng), u(rng), u(rng)} * 0.2;
      put(2 * i, 2 * j, a);
      put(2 * i + 1, 2 * j + 1, a + unit() * len);
      put(2 * i + 1, 2 * j, b);
      put(2 * i, 2 * j + 1, b + unit() * len);
    }
  im.chart_count = 1;
  im.source = "equal-diagonal quads";
  return im;
}

// ---------------------------------------------------------------------------------------------------------
// GPU tests: one engine (with validation) for the suite; every test must add no validation message.

class EngineTest : public test::GpuTest {};

void expectExpansionMatchesCpu(Engine& engine, const GeometryImage& image, VkDeviceSize max_range = 0) {
  SCOPED_TRACE(image.source + " " + std::to_string(image.width) + "x" + std::to_string(image.height));
  UploadOptions upload;
  upload.max_storage_range = max_range;
  auto gpu = uploadMcgim(*engine.device, *engine.expand, image, upload);
  ASSERT_TRUE(gpu) << gpu.error().message;
  if (max_range > 0) {
    EXPECT_GT((*gpu)->bands.size(), 1u);
  }
  ASSERT_TRUE(expand(*engine.device, *engine.expand, **gpu));
  auto out = readExpanded(*engine.device, **gpu);
  ASSERT_TRUE(out) << out.error().message;
  const Reconstruction cpu = reconstruct(image);
  const std::vector<uint32_t> flags = seamFlags(image);

  ASSERT_EQ(out->vertices.size(), image.size());
  size_t position_mismatch = 0, chart_mismatch = 0, flag_mismatch = 0, normal_mismatch = 0;
  float worst_normal = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    const gpu::GpuVertex& v = out->vertices[i];
    if (std::memcmp(&v.position, image.position[i].data(), sizeof(float) * 3) != 0) ++position_mismatch;
    if (v.chart != image.chart[i]) ++chart_mismatch;
    if (v.flags != flags[i]) ++flag_mismatch;
    const Float3& n = cpu.normals[i];
    float d = std::max({std::abs(v.normal.x - n[0]), std::abs(v.normal.y - n[1]), std::abs(v.normal.z - n[2])});
    if (!(d <= 1e-5f)) ++normal_mismatch;
    if (d > worst_normal) worst_normal = d;
  }
  EXPECT_EQ(position_mismatch, 0u) << "positions must be bit for bit";
  EXPECT_EQ(chart_mismatch, 0u);
  EXPECT_EQ(flag_mismatch, 0u);
  EXPECT_EQ(normal_mismatch, 0u) << "largest normal difference " << worst_normal;

  ASSERT_EQ(out->indices.size(), expandIndexCount(image));
  for (uint32_t idx : out->indices) ASSERT_LT(idx, image.size());
  std::vector<std::array<uint32_t, 3>> gpu_triangles = nonDegenerateTriangles(out->indices);
  ASSERT_EQ(gpu_triangles.size(), cpu.triangles.size());
  size_t first_difference = gpu_triangles.size();
  for (size_t t = 0; t < gpu_triangles.size() && first_difference == gpu_triangles.size(); ++t)
    if (gpu_triangles[t] != cpu.triangles[t]) first_difference = t;
  EXPECT_EQ(first_difference, gpu_triangles.size()) << "triangle lists differ (same order expected)";
  // Compaction: exactly the CPU triangles, in order, and an indirect command drawing all of them.
  const bool fits = max_range == 0 || expandIndexCount(image) * sizeof(uint32_t) <= max_range;
  EXPECT_EQ((*gpu)->compacted, expandIndexCount(image) > 0 && fits);
  if ((*gpu)->compacted) {
    EXPECT_EQ(out->indirect.index_count, 3 * cpu.triangles.size());
    EXPECT_EQ(out->indirect.instance_count, 1u);
    EXPECT_EQ(out->indirect.first_index, 0u);
    EXPECT_EQ(out->indirect.vertex_offset, 0);
    std::vector<uint32_t> flat;
    for (const Face& t : cpu.triangles) flat.insert(flat.end(), t.begin(), t.end());
    EXPECT_TRUE(out->compact_indices == flat) << "compacted triangles differ from the CPU reconstruction";
  }
  // Filler triangles reference only undefined samples (the vertex shader clips them).
  for (size_t k = 0; k + 2 < out->indices.size(); k += 3) {
    uint32_t a = out->indices[k], b = out->indices[k + 1], c = out->indices[k + 2];
    if (a == b || b == c || a == c) {
      ASSERT_TRUE(a == b && b == c);
      ASSERT_FALSE(image.defined(a));
    }
  }
}

TEST_F(EngineTest, GpuExpansionMatchesCpuReconstructionOnSyntheticMcgims) {
  expectExpansionMatchesCpu(*engine_, syntheticSphere(12));
  expectExpansionMatchesCpu(*engine_, syntheticTorus(20, 10, 3));
  expectExpansionMatchesCpu(*engine_, syntheticHeightField(33));
}

// The data must discriminate: a fused evaluation of the diagonal test decides differently on some quads.
size_t quadsWhereFusionFlipsTheDiagonal(const GeometryImage& im) {
  auto unfused = [](const Float3& p, const Float3& q) {
    volatile float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    volatile float xx = dx * dx, yy = dy * dy, zz = dz * dz;
    volatile float s = xx + yy;
    return float(s + zz);
  };
  auto fused = [](const Float3& p, const Float3& q) {
    float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return std::fma(dz, dz, std::fma(dy, dy, dx * dx));
  };
  size_t flips = 0;
  for (int y = 0; y + 1 < im.height; ++y)
    for (int x = 0; x + 1 < im.width; ++x) {
      const Float3 &a = im.position[im.index(x, y)], &b = im.position[im.index(x + 1, y)];
      const Float3 &c = im.position[im.index(x + 1, y + 1)], &d = im.position[im.index(x, y + 1)];
      flips += (unfused(a, c) <= unfused(b, d)) != (fused(a, c) <= fused(b, d));
    }
  return flips;
}

TEST_F(EngineTest, GpuExpansionMatchesCpuOnDiagonalTiesAndNearTies) {
  expectExpansionMatchesCpu(*engine_, flatGrid(17));
  for (uint32_t seed : {1u, 2u, 3u}) expectExpansionMatchesCpu(*engine_, nearTieGrid(61, 47, seed));
  GeometryImage equal = equalDiagonalQuads(64, 5);
  EXPECT_GE(quadsWhereFusionFlipsTheDiagonal(equal), 3u);
  expectExpansionMatchesCpu(*engine_, equal);
}

TEST_F(EngineTest, BandedExpansionMatchesCpuWhenOutputsExceedTheStorageRange) {
  // 37 columns: 1184 vertex bytes and 864 index bytes per row; 8 KiB bands force ~7 rows per band.
  expectExpansionMatchesCpu(*engine_, nearTieGrid(37, 50, 7), 8192);
  expectExpansionMatchesCpu(*engine_, syntheticSphere(9), 4096);
}

// Images quantized to 16 bits or fewer upload their codes as RGBA16UI (half the position memory) and the
// shader's dequantization reproduces the CPU's floats bit for bit; 17 bits and more stay RGBA32F.
TEST_F(EngineTest, QuantizedPositionsUploadAs16BitCodesAndExpandAsTheCpu) {
  ASSERT_TRUE(device().storage_rgba16ui) << "the device lacks RGBA16UI storage images";
  for (const GeometryImage& image : {syntheticTorus(20, 10, 3), nearTieGrid(61, 47, 2), equalDiagonalQuads(32, 4)})
    for (int bits : {6, 12, 16, 17}) {
      SCOPED_TRACE(image.source + " at " + std::to_string(bits) + " bits");
      const GeometryImage q = quantizePositions(image, quantizationFor(image, bits));
      auto gpu = uploadMcgim(device(), *engine_->expand, q);
      ASSERT_TRUE(gpu) << gpu.error().message;
      EXPECT_EQ((*gpu)->quantization.has_value(), bits <= 16);
      EXPECT_EQ((*gpu)->positions.format, bits <= 16 ? VK_FORMAT_R16G16B16A16_UINT : VK_FORMAT_R32G32B32A32_SFLOAT);
      expectExpansionMatchesCpu(*engine_, q);
    }
  const GeometryImage banded = quantizePositions(nearTieGrid(37, 50, 7), quantizationFor(nearTieGrid(37, 50, 7), 12));
  expectExpansionMatchesCpu(*engine_, banded, 8192);
}

TEST_F(EngineTest, CompactionScansMoreChunksThanOneScanWorkgroupHolds) {
  // 1039² quads = 1055 chunks of 1024 quads: more than the 1024 invocations of compact_scan.comp.
  GeometryImage big = syntheticHeightField(1040);
  const size_t chunks = (expandIndexCount(big) / 6 + 1023) / 1024;
  ASSERT_GT(chunks, size_t(MCGIM_SCAN_GROUP));
  expectExpansionMatchesCpu(*engine_, big);
}

TEST_F(EngineTest, DegenerateImagesExpandWithoutTriangles) {
  expectExpansionMatchesCpu(*engine_, makeGeometryImage(5, 4));  // all undefined
  GeometryImage line = flatGrid(9);
  line.height = 1;
  line.position.resize(9);
  line.chart.resize(9);
  expectExpansionMatchesCpu(*engine_, line);  // one row: no quads
}

TEST_F(EngineTest, UploadRejectsEmptyAndOversizedImages) {
  GeometryImage empty;
  auto r = uploadMcgim(device(), *engine_->expand, empty);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::BadInput);
  GeometryImage wide;
  wide.width = int(device().properties.limits.maxImageDimension2D) + 1;
  wide.height = 1;
  r = uploadMcgim(device(), *engine_->expand, wide);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::BadInput);
  EXPECT_NE(r.error().message.find("maxImageDimension2D"), std::string::npos);
}

TEST_F(EngineTest, RenderRejectsBadSizesAndEmptyImages) {
  RenderOptions o;
  o.width = 0;
  auto r = renderMcgim(*engine_, syntheticSphere(6), o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::BadUsage);
  o.width = 64;
  o.height = 64;
  r = renderMcgim(*engine_, makeGeometryImage(4, 4), o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::BadInput);
  EXPECT_FALSE(parseRenderMode("phong"));
  for (RenderMode m :
       {RenderMode::Shaded, RenderMode::Charts, RenderMode::Normals, RenderMode::Wireframe, RenderMode::Seams})
    EXPECT_EQ(*parseRenderMode(renderModeName(m)), m);
}

TEST_F(EngineTest, SupersampledRenderIsTheBoxMeanOfTheLargerRender) {
  RenderOptions o;
  o.width = 96;
  o.height = 64;
  o.supersample = 3;
  auto ss = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
  ASSERT_TRUE(ss) << ss.error().message;
  EXPECT_EQ(ss->width, 96);
  EXPECT_EQ(ss->height, 64);
  o.supersample = 1;
  auto one = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
  o.width *= 3;
  o.height *= 3;
  auto large = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
  ASSERT_TRUE(one && large);
  EXPECT_TRUE(downsampleImage(*large, 3).rgba == ss->rgba);
  // Antialiased: silhouette pixels blend the object with the background, so the pictures differ there.
  EXPECT_NE(one->rgba, ss->rgba);
  for (int bad : {0, kMaxSupersample + 1}) {
    o.supersample = bad;
    auto r = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::BadUsage);
    EXPECT_NE(r.error().message.find("supersample"), std::string::npos) << r.error().message;
  }
  o.supersample = kMaxSupersample;
  o.width = int(device().properties.limits.maxFramebufferWidth) / kMaxSupersample + 1;
  o.height = 8;
  auto wide = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
  ASSERT_FALSE(wide);
  EXPECT_EQ(wide.error().code, ErrorCode::BadUsage);
  EXPECT_FALSE(createRenderTarget(device(), 8, 8, 0));
}

TEST(Png, DownsampleIsTheRoundedBoxMeanOfEachBlock) {
  RenderedImage im;
  im.width = 4;
  im.height = 2;
  // Block 0: a channel of 0, 2, 4, 6 (mean 3), one of 255s, one of 1, 2, 2, 2 (1.75 -> 2), alpha 10, 20, 30, 40;
  // block 1: 9, 9, 9, 5 (mean 8), then 9s.
  const uint8_t px[8][4] = {{0, 255, 1, 10}, {2, 255, 2, 20}, {9, 9, 9, 9}, {9, 9, 9, 9},
                            {4, 255, 2, 30}, {6, 255, 2, 40}, {9, 9, 9, 9}, {5, 9, 9, 9}};
  for (const auto& p : px) im.rgba.insert(im.rgba.end(), p, p + 4);
  RenderedImage d = downsampleImage(im, 2);
  ASSERT_EQ(d.width, 2);
  ASSERT_EQ(d.height, 1);
  const std::vector<uint8_t> expected = {3, 255, 2, 25, 8, 9, 9, 9};
  EXPECT_EQ(d.rgba, expected);
  EXPECT_EQ(downsampleImage(im, 1).rgba, im.rgba);
}

// A model whose up axis is +Z, drawn with CameraOptions::up = +Z, is the picture of its +Y-up twin drawn as today.
TEST_F(EngineTest, AModelDrawnAboutItsUpAxisMatchesItsYUpTwin) {
  GeometryImage y_up = syntheticTorus(24, 12, 3);
  for (Float3& p : y_up.position) p = {p[0] * 1.6f, p[1] * 0.7f, p[2]};  // no symmetry of a quarter turn
  for (UpAxis up : {UpAxis::PosZ, UpAxis::NegX}) {
    GeometryImage turned = y_up;
    for (Float3& p : turned.position) {
      const Vec3 q = fromYUp(up, Vec3{p[0], p[1], p[2]});
      p = {float(q.x), float(q.y), float(q.z)};
    }
    RenderOptions o;
    o.width = 160;
    o.height = 120;
    o.camera.yaw_deg = 40;
    o.camera.pitch_deg = 25;
    auto a = renderMcgim(*engine_, y_up, o);
    o.camera.up = up;
    auto b = renderMcgim(*engine_, turned, o);
    ASSERT_TRUE(a && b);
    const ImageDiff d = diffImages(*a, *b, 24);
    EXPECT_LE(d.fraction, 0.005) << upAxisName(up) << ": " << d.differing << " pixels differ";
    o.camera.up = UpAxis::PosY;
    auto c = renderMcgim(*engine_, turned, o);
    ASSERT_TRUE(c);
    EXPECT_GT(diffImages(*a, *c, 24).fraction, 0.05)
        << upAxisName(up) << ": drawn about +Y, the turned model looks different (" << diffImages(*a, *c, 24).fraction
        << ")";
  }
}

TEST_F(EngineTest, RenderingTwiceGivesIdenticalImages) {
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  for (RenderMode m : {RenderMode::Shaded, RenderMode::Wireframe}) {
    o.mode = m;
    auto a = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
    auto b = renderMcgim(*engine_, syntheticTorus(24, 12, 3), o);
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(a->rgba == b->rgba) << renderModeName(m);
  }
}

TEST_F(EngineTest, RenderedObjectIsCentredAndCoversThePicture) {
  RenderOptions o;
  o.width = 128;
  o.height = 96;
  auto im = renderMcgim(*engine_, syntheticSphere(10), o);
  ASSERT_TRUE(im) << im.error().message;
  auto background = [&](int x, int y) {
    const uint8_t* p = &im->rgba[4 * (size_t(y) * 128 + size_t(x))];
    return std::abs(int(p[0]) - 41) <= 1 && std::abs(int(p[1]) - 43) <= 1 && std::abs(int(p[2]) - 51) <= 1;
  };
  EXPECT_TRUE(background(0, 0));
  EXPECT_TRUE(background(127, 95));
  EXPECT_FALSE(background(64, 48));
  size_t covered = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 128; ++x) covered += !background(x, y);
  // The unit sphere's box has bounding radius √3; the camera stands at d = √3·1.05 / sin(20°) (vertical fov
  // 40° is the narrower one), so the silhouette is a disc of tan(asin(1/d)) / tan(20°) half-heights.
  const double kDeg = 3.14159265358979 / 180.0;
  double d = std::sqrt(3.0) * 1.05 / std::sin(20 * kDeg);
  double radius_px = std::tan(std::asin(1.0 / d)) / std::tan(20 * kDeg) * 48.0;
  double expected = 3.14159265358979 * radius_px * radius_px / (128.0 * 96.0);
  EXPECT_NEAR(double(covered) / (128.0 * 96.0), expected, 0.1 * expected);
}

TEST_F(EngineTest, PngRoundTripsRenderedPixels) {
  RenderOptions o;
  o.width = 40;
  o.height = 30;
  auto im = renderMcgim(*engine_, syntheticHeightField(12), o);
  ASSERT_TRUE(im);
  std::string path = std::string(MCGIM_TEST_OUTPUT_DIR) + "/engine_roundtrip.png";
  ASSERT_TRUE(writePng(*im, path));
  auto back = readPng(path);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->width, 40);
  EXPECT_EQ(back->height, 30);
  EXPECT_TRUE(back->rgba == im->rgba);
  EXPECT_FALSE(writePng(*im, std::string(MCGIM_TEST_OUTPUT_DIR) + "/no/such/dir/x.png"));
  EXPECT_FALSE(readPng(std::string(MCGIM_TEST_OUTPUT_DIR) + "/missing.png"));
}

TEST_F(EngineTest, EngineBenchmarkReportsEveryFigure) {
  EngineBenchOptions o;
  o.sizes = {24, 40};
  o.repetitions = 1;
  o.frame_size = 64;
  auto report = benchmarkEngine(*engine_, o);
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->device, device().name());
  ASSERT_EQ(report->rows.size(), 2u);
  for (const EngineBenchRow& r : report->rows) {
    EXPECT_EQ(r.triangles, reconstruct(syntheticHeightField(r.size)).triangles.size());
    EXPECT_TRUE(r.compacted);
    for (double ms :
         {r.expand_ms, r.expand_compacted_ms, r.copy_ms, r.draw_compacted_ms, r.draw_fixed_ms, r.draw_ordinary_ms})
      EXPECT_GT(ms, 0.0);
  }
  EXPECT_NE(formatEngineBench(*report).find("exp/copy"), std::string::npos);
}

// The timer brackets the work: copying the expanded buffers of a 512² MCGIM (14.7 MB) cannot take less than
// the bytes over 200 GB/s (more than any of the machines here moves). lavapipe's timestamps gave 0.04 ms.
TEST_F(EngineTest, BenchmarkTimerBracketsTheWork) {
  auto timer = GpuTimer::create(device());
  ASSERT_TRUE(timer) << timer.error().message;
  auto scene = createBenchScene(*engine_, 512, 64);
  ASSERT_TRUE(scene) << scene.error().message;
  const BenchScene& s = **scene;
  const double bytes = double(s.mcgim->vertices.size + s.mcgim->indices.size);
  auto t = (*timer)->time([&](VkCommandBuffer c) { s.recordCopy(c); });
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_GE(*t, bytes / 200e9) << "copied " << bytes << " bytes in " << *t * 1e3 << " ms";
  EXPECT_EQ((*timer)->wallClock(), device().properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
}

using test::expectMatchesGolden;

// A built MCGIM (assets/horse.ply through the builder, stored as the test's input so the goldens test the
// engine alone): every mode, and the GPU expansion against the CPU.
TEST_F(EngineTest, BuiltHorseMatchesCpuAndGoldens) {
  auto horse = readMcgim(std::string(MCGIM_TEST_DATA_DIR) + "/../golden/horse_mcgim.exr");
  ASSERT_TRUE(horse) << horse.error().message;
  const std::vector<uint32_t> seams = seamFlags(*horse);
  const size_t seam_samples = size_t(std::count(seams.begin(), seams.end(), gpu::kVertexSeam));
  std::printf("horse MCGIM %dx%d, %u charts, %zu seam samples\n", horse->width, horse->height, horse->chart_count,
              seam_samples);
  EXPECT_GT(seam_samples, 0u) << "a zippered MCGIM has unified samples";
  expectExpansionMatchesCpu(*engine_, *horse);
  RenderOptions o;
  o.width = 256;
  o.height = 192;
  o.camera.yaw_deg = 60;
  o.camera.pitch_deg = 10;
  for (RenderMode m :
       {RenderMode::Shaded, RenderMode::Charts, RenderMode::Normals, RenderMode::Wireframe, RenderMode::Seams}) {
    o.mode = m;
    o.camera.margin = m == RenderMode::Wireframe ? 0.1 : 1.05;  // the wires only resolve zoomed in
    auto im = renderMcgim(*engine_, *horse, o);
    ASSERT_TRUE(im) << im.error().message;
    expectMatchesGolden(*im, std::string("horse_") + renderModeName(m));
  }
}

TEST_F(EngineTest, RenderModesMatchGoldens) {
  RenderOptions o;
  o.width = 192;
  o.height = 144;
  const GeometryImage torus = syntheticTorus(28, 14, 3);
  for (RenderMode m :
       {RenderMode::Shaded, RenderMode::Charts, RenderMode::Normals, RenderMode::Wireframe, RenderMode::Seams}) {
    o.mode = m;
    auto im = renderMcgim(*engine_, torus, o);
    ASSERT_TRUE(im) << im.error().message;
    expectMatchesGolden(*im, std::string("torus_") + renderModeName(m));
  }
  o.mode = RenderMode::Shaded;
  o.camera.yaw_deg = -40;
  o.camera.pitch_deg = 35;
  auto sphere = renderMcgim(*engine_, syntheticSphere(14), o);
  ASSERT_TRUE(sphere);
  expectMatchesGolden(*sphere, "sphere_shaded");
  o.mode = RenderMode::Charts;
  auto height = renderMcgim(*engine_, syntheticHeightField(24), o);
  ASSERT_TRUE(height);
  expectMatchesGolden(*height, "heightfield_charts");
}

// A chain built from assets/horse.ply (--budget 16384: three levels, stored as the test's input).
std::vector<GeometryImage> horseLevels() {
  auto levels = readMcgimLevels(std::string(MCGIM_TEST_DATA_DIR) + "/../golden/horse_levels.exr");
  EXPECT_TRUE(levels) << levels.error().message;
  return levels ? std::move(*levels) : std::vector<GeometryImage>{};
}

TEST_F(EngineTest, EveryLevelOfAChainExpandsOnceAsTheCpuAndTwoLevelsMatchGoldens) {
  const std::vector<GeometryImage> levels = horseLevels();
  ASSERT_EQ(levels.size(), 3u);
  for (const GeometryImage& level : levels) expectExpansionMatchesCpu(*engine_, level);
  // The chain resident at once, expanded in one submission: each level's triangles are its own CPU ones.
  auto chain = uploadMcgimChain(device(), *engine_->expand, levels);
  ASSERT_TRUE(chain) << chain.error().message;
  ASSERT_TRUE(expandChain(device(), *engine_->expand, **chain));
  ASSERT_EQ((*chain)->levels.size(), levels.size());
  for (size_t k = 0; k < levels.size(); ++k) {
    auto out = readExpanded(device(), *(*chain)->levels[k]);
    ASSERT_TRUE(out) << out.error().message;
    std::vector<uint32_t> flat;
    for (const Face& t : reconstruct(levels[k]).triangles) flat.insert(flat.end(), t.begin(), t.end());
    EXPECT_TRUE(out->compact_indices == flat) << "level " << k;
    EXPECT_EQ((*chain)->errors[k], levels[k].error->max * (*chain)->bounds.diagonal());
  }
  RenderOptions o;
  o.width = 256;
  o.height = 192;
  o.camera.yaw_deg = 60;
  o.camera.pitch_deg = 10;
  for (int k : {1, 2}) {
    o.level = k;
    size_t drawn = 99;
    auto im = renderMcgimLevels(*engine_, levels, o, &drawn);
    ASSERT_TRUE(im) << im.error().message;
    EXPECT_EQ(drawn, size_t(k));
    expectMatchesGolden(*im, "horse_level" + std::to_string(k) + "_shaded");
  }
  o.level = 3;
  auto missing = renderMcgimLevels(*engine_, levels, o);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::BadUsage);
}

TEST_F(EngineTest, AutoLevelIsNeverFinerAtTwiceTheDistanceAndCoarsensFarAway) {
  const std::vector<GeometryImage> levels = horseLevels();
  ASSERT_EQ(levels.size(), 3u);
  RenderOptions o;
  o.width = 256;
  o.height = 256;
  o.level = kAutoLevel;
  size_t previous = 0, coarsest = 0;
  for (double margin : {0.6, 1.05, 2.1, 4.2, 8.4, 16.8}) {  // each twice as far as the last (from 1.05 on)
    o.camera.margin = margin;
    size_t drawn = 99;
    auto im = renderMcgimLevels(*engine_, levels, o, &drawn);
    ASSERT_TRUE(im) << im.error().message;
    EXPECT_GE(drawn, previous) << "margin " << margin;
    // The level drawn is the one chooseLevel picks for this camera.
    const Camera camera = frameBox(measureMesh(reconstructionMesh(levels[0], false)).bbox, 1.0, o.camera);
    const double fov = o.camera.fov_deg * 3.14159265358979323846 / 180;
    EXPECT_EQ(drawn, chooseLevel(levelErrors(levels),
                                 distanceToBounds({camera.eye.x, camera.eye.y, camera.eye.z},
                                                  measureMesh(reconstructionMesh(levels[0], false)).bbox),
                                 fov, o.height, o.pixel_error));
    previous = drawn;
    coarsest = std::max(coarsest, drawn);
  }
  EXPECT_EQ(coarsest, levels.size() - 1) << "far away, the coarsest level is drawn";
}

}  // namespace
}  // namespace mcgim
