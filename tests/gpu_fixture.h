// What the GPU suites (test_engine, test_texture) share: one engine with validation layers per suite, and the
// pixel-diff against tests/golden/.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "png.h"
#include "renderer.h"

namespace mcgim::test {

// Set before any Vulkan call of a test program that includes this: lavapipe only, a fixed rasterizer thread
// count (the goldens are lavapipe images), no device choice or GPU timeout from the environment.
inline const bool kLavapipeEnvironment = [] {
  setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
  setenv("VK_ICD_FILENAMES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
  setenv("LP_NUM_THREADS", "2", 1);
  unsetenv("MCGIM_DEVICE");
  unsetenv("MCGIM_GPU_TIMEOUT");
  return true;
}();

// One engine (validation on) for the suite; a test fails on any validation message it adds, and every test of
// the suite fails when creating the engine added one.
class GpuTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_TRUE(kLavapipeEnvironment);  // odr-used here, so every program with a GPU suite sets it up
    DeviceOptions o;
    o.validation = true;
    auto e = createEngine(o);
    if (!e) {
      setup_error_ = e.error().message;
      return;
    }
    engine_ = std::move(*e).release();
    setup_messages_ = engine_->device->messageCount();
  }
  static void TearDownTestSuite() {
    delete engine_;
    engine_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(engine_, nullptr) << "engine set-up failed: " << setup_error_;
    EXPECT_EQ(setup_messages_, 0u) << "validation messages while creating the engine";
    messages_before_ = engine_->device->messageCount();
  }
  void TearDown() override {
    if (!engine_) return;
    vkDeviceWaitIdle(engine_->device->device);
    EXPECT_EQ(engine_->device->messageCount(), messages_before_) << "validation messages in this test";
  }
  Device& device() { return *engine_->device; }

  static inline Engine* engine_ = nullptr;
  static inline std::string setup_error_;
  static inline size_t setup_messages_ = 0;
  size_t messages_before_ = 0;
};

// llvmpipe compiles shaders for the host CPU, so pixels may move slightly: a pixel differs when a channel is off
// by more than kPixelThreshold, and at most kMaxDifferingFraction of the pixels may differ (edge pixels of
// silhouettes and wire lines are the ones that move).
constexpr int kPixelThreshold = 24;
constexpr double kMaxDifferingFraction = 0.01;

// `actual` against tests/golden/NAME.png (MCGIM_BLESS=1 writes it instead); on a mismatch NAME.actual.png and
// NAME.diff.png go to MCGIM_TEST_OUTPUT_DIR.
inline void expectMatchesGolden(const RenderedImage& actual, const std::string& name) {
  const std::string golden = std::string(MCGIM_TEST_DATA_DIR) + "/../golden/" + name + ".png";
  const char* bless = std::getenv("MCGIM_BLESS");
  if (bless && std::string(bless) == "1") {
    ASSERT_TRUE(writePng(actual, golden));
    std::printf("blessed %s\n", golden.c_str());
    return;
  }
  auto expected = readPng(golden);
  ASSERT_TRUE(expected) << expected.error().message << " (MCGIM_BLESS=1 writes it)";
  ImageDiff d = diffImages(actual, *expected, kPixelThreshold);
  if (!d.same_size || d.fraction > kMaxDifferingFraction) {
    const std::string base = std::string(MCGIM_TEST_OUTPUT_DIR) + "/" + name;
    (void)writePng(actual, base + ".actual.png");
    if (d.same_size) (void)writePng(d.diff, base + ".diff.png");
  }
  EXPECT_TRUE(d.same_size) << name << ": " << actual.width << "x" << actual.height << " vs golden " << expected->width
                           << "x" << expected->height;
  EXPECT_LE(d.fraction, kMaxDifferingFraction)
      << name << ": " << d.differing << " pixels differ by more than " << kPixelThreshold << " (max difference "
      << d.max_difference << "); actual and diff in " << MCGIM_TEST_OUTPUT_DIR;
}

}  // namespace mcgim::test
