// The viewer: GPU-free logic (camera, chart table, 2D picture, present mode, flags), then scripted
// runs in a real window under Xvfb on lavapipe with the validation layers on (any message fails).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "mcgim_file.h"
#include "mesh.h"
#include "png.h"
#include "swapchain.h"
#include "synthetic.h"
#include "texture.h"
#include "viewer_cli.h"
#include "viewer_model.h"
#include "x_display.h"

namespace mcgim {
namespace {

const std::string kOut = std::string(MCGIM_TEST_OUTPUT_DIR) + "/viewer";

TEST(Viewer, PresentModeFollowsVsync) {
  using viewer::choosePresentMode;
  std::vector<VkPresentModeKHR> all = {VK_PRESENT_MODE_IMMEDIATE_KHR, VK_PRESENT_MODE_MAILBOX_KHR,
                                       VK_PRESENT_MODE_FIFO_KHR};
  EXPECT_EQ(choosePresentMode(all, true), VK_PRESENT_MODE_FIFO_KHR);
  EXPECT_EQ(choosePresentMode(all, false), VK_PRESENT_MODE_MAILBOX_KHR);
  EXPECT_EQ(choosePresentMode({VK_PRESENT_MODE_FIFO_KHR, VK_PRESENT_MODE_IMMEDIATE_KHR}, false),
            VK_PRESENT_MODE_IMMEDIATE_KHR);
  EXPECT_EQ(choosePresentMode({VK_PRESENT_MODE_FIFO_KHR}, false), VK_PRESENT_MODE_FIFO_KHR);
}

TEST(Viewer, ChartColourFollowsTheShaderHueSteps) {
  // hsv(h, 0.6, 0.95) of mesh.frag: h = 0 is red with the other channels at v·(1 − s).
  std::array<float, 3> c0 = viewer::chartColor(0);
  EXPECT_NEAR(c0[0], 0.95f, 1e-6f);
  EXPECT_NEAR(c0[1], 0.95f * 0.4f, 1e-6f);
  EXPECT_NEAR(c0[2], 0.95f * 0.4f, 1e-6f);
  for (uint32_t c = 0; c < 64; ++c) {
    std::array<float, 3> a = viewer::chartColor(c), b = viewer::chartColor(c + 1);
    float d = std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
    EXPECT_GT(d, 0.1f) << "charts " << c << " and " << c + 1 << " look alike";
    for (float v : a) EXPECT_TRUE(v >= 0.0f && v <= 1.0f);
  }
}

TEST(Viewer, ChartTableCoversEverySampleAndTheSurface) {
  GeometryImage sphere = syntheticSphere(12);
  Reconstruction rec = reconstruct(sphere);
  std::vector<viewer::ChartRow> rows = viewer::chartTable(sphere, rec, nullptr);
  ASSERT_EQ(rows.size(), sphere.chart_count);
  size_t samples = 0;
  double area = 0;
  for (const viewer::ChartRow& r : rows) {
    samples += r.samples;
    area += r.area;
    EXPECT_LT(r.stretch, 0) << "no atlas: stretch unknown";
  }
  EXPECT_EQ(samples, countDefined(sphere));
  // Inscribed in the unit sphere: a little less than 4π, and the six faces alike.
  const double kPi = 3.14159265358979323846;
  EXPECT_LT(area, 4 * kPi);
  EXPECT_GT(area, 0.95 * 4 * kPi);
  for (const viewer::ChartRow& r : rows) EXPECT_NEAR(r.area, area / 6, 1e-6 * area);
  viewer::ModelStats stats = viewer::modelStats(sphere, nullptr);
  EXPECT_EQ(stats.triangles, rec.triangles.size());
  EXPECT_EQ(stats.defined_samples, samples);
}

TEST(Viewer, PictureDimsTheUnselectedCharts) {
  GeometryImage sphere = syntheticSphere(8);
  std::vector<uint8_t> plain = viewer::geometryImagePicture(sphere);
  std::vector<uint8_t> selected = viewer::geometryImagePicture(sphere, 2);
  ASSERT_EQ(plain.size(), sphere.size() * 4);
  for (size_t i = 0; i < sphere.size(); ++i) {
    int sum_plain = plain[4 * i] + plain[4 * i + 1] + plain[4 * i + 2];
    int sum_sel = selected[4 * i] + selected[4 * i + 1] + selected[4 * i + 2];
    if (!sphere.defined(i)) {
      EXPECT_LT(sum_plain, 3 * 40) << "undefined samples are dark";
      EXPECT_EQ(sum_plain, sum_sel);
    } else if (sphere.chart[i] == 2) {
      EXPECT_GT(sum_sel, sum_plain);
    } else {
      EXPECT_LT(sum_sel, sum_plain);
    }
  }
  EXPECT_EQ(viewer::sampleAt(sphere, 0.0, 0.0), 0);
  EXPECT_EQ(viewer::sampleAt(sphere, 0.9999, 0.9999), long(sphere.size() - 1));
  EXPECT_EQ(viewer::sampleAt(sphere, 1.0, 0.5), -1);
  EXPECT_EQ(viewer::sampleAt(sphere, -0.1, 0.5), -1);
}

TEST(Viewer, OrbitCameraFramesLikeTheEngine) {
  Box3 box;
  box.add({-0.1, 0.0, 0.2});
  box.add({0.15, 0.12, 0.31});
  CameraOptions o;
  Camera engine = frameBox(box, 16.0 / 9.0, o);
  Camera mine = viewer::toCamera(viewer::frameOrbit(box, 16.0 / 9.0, o), 16.0 / 9.0);
  const float tol = 1e-5f * float(box.diagonal());
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(mine.eye[k], engine.eye[k], tol);
    EXPECT_NEAR(mine.target[k], engine.target[k], tol);
  }
}

TEST(Viewer, OrbitPanAndZoomMoveTheCameraAsDragged) {
  Box3 box;
  box.add({0, 0, 0});
  box.add({1, 1, 1});
  viewer::OrbitCamera o = viewer::frameOrbit(box, 1.0);
  const double d0 = o.distance;
  viewer::OrbitCamera panned = o;
  viewer::panBy(panned, 100, 0, 500);
  EXPECT_DOUBLE_EQ(panned.distance, d0);
  // Dragging right moves the scene right: the target moves to the camera's left (−x seen from +z at yaw 0).
  viewer::OrbitCamera front = o;
  front.yaw_deg = 0;
  front.pitch_deg = 0;
  viewer::panBy(front, 100, 0, 500);
  EXPECT_LT(front.target.x, o.target.x);
  EXPECT_NEAR(front.target.y, o.target.y, 1e-12);
  viewer::zoomBy(o, 1);
  EXPECT_LT(o.distance, d0);
  viewer::zoomBy(o, -1);
  EXPECT_NEAR(o.distance, d0, 1e-12 * d0);
  viewer::orbitBy(o, 0, 1e6);
  EXPECT_LE(o.pitch_deg, 89.0);
}

TEST(Viewer, CliParsesTheScriptedFlags) {
  CLI::App app;
  ViewerOptions o;
  addViewerOptions(app, o, true);
  std::vector<std::string> args = {"horse.exr", "--frames",       "12",      "--screenshot", "out.png",  "--orbit",
                                   "45",        "--select-chart", "3",       "--resize",     "800x600",  "--pick",
                                   "10,20",     "--size",         "640x480", "--no-vsync",   "--budget", "4096"};
  std::vector<const char*> argv = {"view"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  ASSERT_NO_THROW(app.parse(int(argv.size()), argv.data()));
  EXPECT_EQ(o.file, "horse.exr");
  EXPECT_EQ(o.frames, 12);
  EXPECT_EQ(o.screenshot, "out.png");
  EXPECT_DOUBLE_EQ(o.orbit_deg, 45);
  EXPECT_EQ(o.select_chart, 3);
  EXPECT_EQ(o.resize_width, 800);
  EXPECT_EQ(o.resize_height, 600);
  EXPECT_EQ(o.pick_x, 10);
  EXPECT_EQ(o.pick_y, 20);
  EXPECT_EQ(o.width, 640);
  EXPECT_EQ(o.height, 480);
  EXPECT_FALSE(o.vsync);
  EXPECT_EQ(o.build.pack.budget, 4096u);

  CLI::App bad;
  ViewerOptions ob;
  addViewerOptions(bad, ob, false);
  std::vector<const char*> bad_argv = {"view", "x.exr", "--resize", "800by600"};
  EXPECT_THROW(bad.parse(int(bad_argv.size()), bad_argv.data()), CLI::ValidationError);
}

// An X server for the window tests: the one in DISPLAY, else an Xvfb started here (killed at the end).
class ViewerWindow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("VK_DRIVER_FILES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
    setenv("VK_ICD_FILENAMES", "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json", 1);
    setenv("LP_NUM_THREADS", "2", 1);
    setenv("MCGIM_DEVICE", "llvmpipe", 1);
    std::filesystem::create_directories(kOut);
    test::XDisplay::start("1600x1200x24");
  }
  static void TearDownTestSuite() { test::XDisplay::stop(); }
  void SetUp() override {
    ASSERT_TRUE(test::XDisplay::available()) << "no X display: install xvfb (Xvfb) or set DISPLAY";
  }
  static std::string sphereFile() {
    std::string path = kOut + "/sphere.exr";
    EXPECT_TRUE(writeMcgim(syntheticSphere(24), path).ok());
    return path;
  }
  static ViewerOptions scripted(const std::string& file, int frames) {
    ViewerOptions o;
    o.file = file;
    o.frames = frames;
    o.validation = true;
    o.vsync = false;
    return o;
  }
};

// Meshes the run builds, built in a second or two: 12 charts, 4,096 samples, no §4.6, a rough PSNR.
void buildFast(ViewerOptions& o) {
  o.build.pack.budget = 4096;
  o.build.chartify.charts = 12;
  o.build.optimize_enabled = false;
  o.psnr_samples = 20000;
}

struct Rgb {
  int r, g, b;
};
Rgb pixel(const RenderedImage& im, int x, int y) {
  const uint8_t* p = &im.rgba[(size_t(y) * size_t(im.width) + size_t(x)) * 4];
  return {p[0], p[1], p[2]};
}
// The clear colour of the 3D view (the engine's, 0.16, 0.17, 0.20).
bool isBackground(Rgb p) { return std::abs(p.r - 41) <= 8 && std::abs(p.g - 43) <= 8 && std::abs(p.b - 51) <= 8; }

// The 3D view right of the panel: the share of pixels covered by the model, and of those highlighted
// (yellow blended over grey: red and green well above blue).
struct ViewStats {
  double coverage = 0;
  size_t model = 0, highlight = 0;
};
ViewStats viewStats(const RenderedImage& im) {
  ViewStats s;
  size_t total = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 440; x < im.width; ++x, ++total) {
      Rgb p = pixel(im, x, y);
      if (!isBackground(p)) ++s.model;
      if (p.r - p.b > 80 && p.g - p.b > 50) ++s.highlight;
    }
  s.coverage = total ? double(s.model) / double(total) : 0.0;
  return s;
}

// A geometry image of 4M samples (the sphere's 6 charts of 820² samples, 2462×1641): drawn (the expansion in
// bands within the device's storage-buffer range), picked and shown in the 2D view without a validation message.
TEST_F(ViewerWindow, AFourMillionSampleMcgimIsDrawnPickedAndShownIn2D) {
  const int n = 820;
  const std::string path = kOut + "/sphere_4m.exr";
  const GeometryImage big = syntheticSphere(n);
  ASSERT_GE(big.size(), 4000000u);
  ASSERT_TRUE(writeMcgim(big, path).ok());
  ViewerOptions o = scripted(path, 3);
  o.select_chart = 1;
  o.pick_x = o.width / 2;  // the framed model is centred in the window
  o.pick_y = o.height / 2;
  o.screenshot = kOut + "/sphere_4m.png";
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_EQ(report->frames, 3);
  EXPECT_EQ(report->triangles, size_t(6) * 2 * (n - 1) * (n - 1));
  EXPECT_GE(report->picked_chart, 0) << "the centre of the view is on the sphere";
  EXPECT_LT(report->picked_chart, 6);
  std::printf("4M-sample MCGIM: median frame %.1f ms on %s\n", report->median_frame_ms, report->device.c_str());
  auto shot = readPng(o.screenshot);
  ASSERT_TRUE(shot.ok()) << shot.error().message;
  const ViewStats v = viewStats(*shot);
  EXPECT_GT(v.coverage, 0.15) << "the sphere is in the view";
  EXPECT_GT(v.highlight, 0u) << "the picked chart is highlighted";
  // The 2D view (bottom of the panel) shows the selected chart in its picture colour (not the panel's text).
  ASSERT_GE(report->selected_chart, 0);
  const std::vector<uint8_t> picture = viewer::geometryImagePicture(big, uint32_t(report->selected_chart));
  size_t first = 0;
  while (first < big.size() && big.chart[first] != uint32_t(report->selected_chart)) ++first;
  ASSERT_LT(first, big.size());
  const Rgb expected{picture[4 * first], picture[4 * first + 1], picture[4 * first + 2]};
  size_t in_picture = 0;
  for (int y = shot->height / 2; y < shot->height; ++y)
    for (int x = 16; x < 420; ++x) {
      Rgb p = pixel(*shot, x, y);
      in_picture +=
          std::abs(p.r - expected.r) <= 12 && std::abs(p.g - expected.g) <= 12 && std::abs(p.b - expected.b) <= 12;
    }
  EXPECT_GT(in_picture, 500u) << "the selected chart shows in the 2D view";
}

// The viewer shows a model about the up axis its MCGIM records, and --up overrides it.
TEST_F(ViewerWindow, TheModelIsShownAboutItsRecordedUpAxisUnlessOneIsGiven) {
  GeometryImage sphere = syntheticSphere(16);
  sphere.attributes[kUpAttribute] = "+z";
  const std::string path = kOut + "/sphere_up_z.exr";
  ASSERT_TRUE(writeMcgim(sphere, path).ok());
  auto recorded = runViewer(scripted(path, 2));
  ASSERT_TRUE(recorded.ok()) << recorded.error().message;
  EXPECT_EQ(recorded->up, "+z");
  ViewerOptions o = scripted(path, 2);
  o.up = UpAxis::NegX;
  auto given = runViewer(o);
  ASSERT_TRUE(given.ok()) << given.error().message;
  EXPECT_EQ(given->up, "-x");
  auto plain = runViewer(scripted(sphereFile(), 2));
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_EQ(plain->up, "+y");
  EXPECT_EQ(recorded->validation_messages + given->validation_messages + plain->validation_messages, 0u);
}

TEST_F(ViewerWindow, ScriptedRunShowsTheModelAndTheOverlay) {
  ViewerOptions o = scripted(sphereFile(), 8);
  o.screenshot = kOut + "/scripted.png";
  o.orbit_deg = 40;
  o.select_chart = 1;
  std::filesystem::remove(o.screenshot);
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_EQ(report->frames, 8);
  EXPECT_EQ(report->selected_chart, 1);
  auto shot = readPng(o.screenshot);
  ASSERT_TRUE(shot.ok()) << shot.error().message;
  ASSERT_EQ(shot->width, report->framebuffer_width);
  ASSERT_EQ(shot->height, report->framebuffer_height);
  const int h = shot->height;
  // The overlay panel: fixed at (8, 8), 420 wide, the full height; ImGui's dark window background and text.
  size_t panel = 0, panel_total = 0;
  for (int y = 16; y < h - 16; y += 2)
    for (int x = 16; x < 420; x += 2, ++panel_total) panel += !isBackground(pixel(*shot, x, y));
  EXPECT_GT(double(panel) / double(panel_total), 0.9) << "the panel covers its region";
  const ViewStats v = viewStats(*shot);
  EXPECT_GT(v.coverage, 0.15) << "the model's silhouette is in the view";
  EXPECT_LT(v.coverage, 0.95);
  // The 2D geometry-image view (bottom of the panel): the selected chart bright, the others dimmed.
  const GeometryImage sphere = syntheticSphere(24);
  std::vector<uint8_t> expected = viewer::geometryImagePicture(sphere, 1);
  size_t picture_bright = 0, bright_expected = 0;
  for (size_t i = 0; i < sphere.size(); ++i)
    bright_expected += expected[4 * i] + expected[4 * i + 1] + expected[4 * i + 2] > 3 * 160;
  for (int y = h / 2; y < h; ++y)
    for (int x = 16; x < 420; ++x) {
      Rgb p = pixel(*shot, x, y);
      if (p.r > 160 && p.g > 160 && p.b > 160 && p.b > p.r) ++picture_bright;  // chart 1's light blue
    }
  EXPECT_GT(bright_expected, 0u);
  EXPECT_GT(picture_bright, 500u) << "the selected chart shows in the 2D view";
}

// Multisampling (the default, --msaa 4) antialiases the silhouette: against the single-sample picture of the same
// frame, the pixels that change by more than a few levels lie on the single-sample silhouette (a 3×3 neighbourhood
// with background and model pixels), and there are many of them.
TEST_F(ViewerWindow, MultisamplingAntialiasesTheSilhouette) {
  const std::string file = sphereFile();
  RenderedImage shots[2];
  for (int k = 0; k < 2; ++k) {
    ViewerOptions o = scripted(file, 3);
    o.mode = "normals";  // bright against the background (the shaded silhouette is dark, like the clear colour)
    o.msaa = k == 0 ? 1 : 4;
    o.screenshot = kOut + (k == 0 ? "/msaa1.png" : "/msaa4.png");
    auto report = runViewer(o);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_EQ(report->validation_messages, 0u);
    EXPECT_EQ(report->msaa_samples, o.msaa);
    auto shot = readPng(o.screenshot);
    ASSERT_TRUE(shot.ok()) << shot.error().message;
    shots[k] = std::move(*shot);
  }
  ASSERT_EQ(shots[0].width, shots[1].width);
  size_t changed = 0, on_silhouette = 0;
  for (int y = 1; y + 1 < shots[0].height; ++y)
    for (int x = 441; x + 1 < shots[0].width; ++x) {
      Rgb a = pixel(shots[0], x, y), b = pixel(shots[1], x, y);
      if (std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)}) <= 16) continue;
      ++changed;
      bool background = false, model = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) (isBackground(pixel(shots[0], x + dx, y + dy)) ? background : model) = true;
      on_silhouette += background && model;
    }
  EXPECT_GT(changed, 200u);
  EXPECT_GE(double(on_silhouette), 0.9 * double(changed)) << on_silhouette << " of " << changed;
}

TEST_F(ViewerWindow, WindowResizeDuringTheRunDoesNotCrash) {
  ViewerOptions o = scripted(sphereFile(), 9);
  o.resize_width = 700;
  o.resize_height = 500;
  o.screenshot = kOut + "/resized.png";
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_EQ(report->frames, 9);
  EXPECT_EQ(report->framebuffer_width, 700);
  EXPECT_EQ(report->framebuffer_height, 500);
  auto shot = readPng(o.screenshot);
  ASSERT_TRUE(shot.ok()) << shot.error().message;
  EXPECT_EQ(shot->width, 700);
  EXPECT_EQ(shot->height, 500);
}

TEST_F(ViewerWindow, ClickPicksTheChartUnderTheCursorAndHighlightsIt) {
  // The framed model is centred in the window: its centre pixel is on the surface, a corner is not.
  ViewerOptions o = scripted(sphereFile(), 3);
  o.orbit_deg = 30;
  o.pick_x = o.width / 2;
  o.pick_y = o.height / 2;
  o.screenshot = kOut + "/picked.png";
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_GE(report->picked_chart, 0);
  EXPECT_LT(report->picked_chart, 6);
  EXPECT_EQ(report->selected_chart, report->picked_chart);
  auto shot = readPng(o.screenshot);
  ASSERT_TRUE(shot.ok()) << shot.error().message;
  ViewStats v = viewStats(*shot);
  EXPECT_GT(v.highlight, v.model / 20) << "the picked chart is highlighted in 3D";
  EXPECT_LT(v.highlight, v.model * 9 / 10) << "only the picked chart is highlighted";
  Rgb centre = pixel(*shot, o.width / 2, o.height / 2);
  EXPECT_GT(centre.r - centre.b, 80) << "the pixel clicked is on the highlighted chart";

  o.pick_x = o.width - 2;
  o.pick_y = 2;
  o.screenshot = kOut + "/picked_background.png";
  auto corner = runViewer(o);
  ASSERT_TRUE(corner.ok()) << corner.error().message;
  EXPECT_EQ(corner->picked_chart, -1);
  EXPECT_EQ(corner->selected_chart, -1);
  auto none = readPng(o.screenshot);
  ASSERT_TRUE(none.ok()) << none.error().message;
  EXPECT_EQ(viewStats(*none).highlight, 0u) << "nothing is highlighted";
}

TEST_F(ViewerWindow, MeshIsBuiltInTheBackgroundAndShown) {
  ViewerOptions o = scripted(std::string(MCGIM_ASSETS_DIR) + "/fandisk.obj", 3);
  buildFast(o);
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_EQ(report->frames, 3);
  EXPECT_GT(report->triangles, 0u);
  EXPECT_FALSE(report->drew_source);

  // The same mesh drawn as an ordinary indexed mesh (the performance comparison).
  o.draw_source = true;
  auto source = runViewer(o);
  ASSERT_TRUE(source.ok()) << source.error().message;
  EXPECT_EQ(source->validation_messages, 0u);
  EXPECT_TRUE(source->drew_source);
  auto mesh = loadMesh(o.file);
  ASSERT_TRUE(mesh.ok());
  EXPECT_EQ(source->triangles, mesh->faces.size());
}

// A chain of levels: a forced level is drawn (its triangles reported), the automatic choice coarsens when the
// camera moves away (the scripted orbit does not change the distance: the window shrinks instead, halving the
// pixels the error covers), and a level the file lacks is refused.
TEST_F(ViewerWindow, ForcedAndAutomaticLevelsOfDetailAreDrawnAndReported) {
  const std::string chain = std::string(MCGIM_TEST_DATA_DIR) + "/../golden/horse_levels.exr";
  auto levels = readMcgimLevels(chain);
  ASSERT_TRUE(levels.ok()) << levels.error().message;
  ASSERT_EQ(levels->size(), 3u);
  for (int level : {0, 1, 2}) {
    ViewerOptions o = scripted(chain, 2);
    o.level = level;
    auto report = runViewer(o);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_EQ(report->validation_messages, 0u);
    EXPECT_EQ(report->levels, 3u);
    EXPECT_EQ(report->drawn_level, size_t(level));
    EXPECT_EQ(report->triangles, measureReconstruction((*levels)[size_t(level)]).triangles);
  }
  size_t previous = 0;
  for (int height : {720, 180, 45}) {
    ViewerOptions o = scripted(chain, 2);
    o.width = 4 * height / 3 + 440;
    o.height = height;
    auto report = runViewer(o);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_GE(report->drawn_level, previous) << "window height " << height;
    previous = report->drawn_level;
  }
  EXPECT_GT(previous, 0u) << "a small window draws a coarser level";
  ViewerOptions bad = scripted(chain, 2);
  bad.level = 3;
  auto refused = runViewer(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("no level 3"), std::string::npos) << refused.error().message;
}

// Normal maps beside a chain: every level shades with its own (the checkbox's state at exit is reported), and a
// scripted run asking for maps that are not there fails with a clear error.
TEST_F(ViewerWindow, NormalMapsBesideAChainShadeEveryLevel) {
  const std::string chain = kOut + "/nm_horse.exr";
  std::filesystem::copy_file(std::string(MCGIM_TEST_DATA_DIR) + "/../golden/horse_levels.exr", chain,
                             std::filesystem::copy_options::overwrite_existing);
  auto levels = readMcgimLevels(chain);
  ASSERT_TRUE(levels.ok());
  for (size_t k = 0; k < levels->size(); ++k) std::filesystem::remove(normalMapPath(chain, k));
  ViewerOptions without = scripted(chain, 2);
  without.normal_map = true;
  auto refused = runViewer(without);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("no normal maps"), std::string::npos) << refused.error().message;
  auto source = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  ASSERT_TRUE(source.ok());
  auto maps = bakeNormalMaps(*levels, *source, 1);
  ASSERT_TRUE(maps.ok()) << maps.error().message;
  for (size_t k = 0; k < maps->size(); ++k) ASSERT_TRUE(writePng((*maps)[k], normalMapPath(chain, k)).ok());
  for (int level : {0, 2}) {
    ViewerOptions o = scripted(chain, 2);
    o.normal_map = true;
    o.level = level;
    auto report = runViewer(o);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_EQ(report->validation_messages, 0u);
    EXPECT_TRUE(report->drew_normal_map);
    EXPECT_EQ(report->drawn_level, size_t(level));
  }
}

TEST_F(ViewerWindow, EveryRenderModeDrawsWithoutValidationMessages) {
  for (const char* mode : {"shaded", "charts", "normals", "wireframe", "seams"}) {
    ViewerOptions o = scripted(sphereFile(), 2);
    o.mode = mode;
    o.select_chart = 0;
    auto report = runViewer(o);
    ASSERT_TRUE(report.ok()) << mode << ": " << report.error().message;
    EXPECT_EQ(report->validation_messages, 0u) << mode;
    EXPECT_EQ(report->frames, 2) << mode;
  }
  ViewerOptions bad = scripted(sphereFile(), 2);
  bad.mode = "glossy";
  auto report = runViewer(bad);
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.error().code, ErrorCode::BadUsage);
}

// A file dropped on the window (through GLFW's drop callback) replaces the model once it is built; a file that
// cannot be loaded leaves the model shown and is reported in the window, not as a failure of the run.
TEST_F(ViewerWindow, DroppedFileIsBuiltAndReplacesTheModel) {
  ViewerOptions o = scripted(sphereFile(), 6);
  o.drop_file = std::string(MCGIM_ASSETS_DIR) + "/fandisk.obj";
  buildFast(o);
  auto report = runViewer(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report->validation_messages, 0u);
  EXPECT_EQ(report->models_shown, 2);
  EXPECT_EQ(report->shown_file, o.drop_file);
  EXPECT_GT(report->triangles, 0u);

  ViewerOptions bad = scripted(sphereFile(), 4);
  bad.drop_file = kOut + "/dropped_but_missing.obj";
  auto kept = runViewer(bad);
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  EXPECT_EQ(kept->validation_messages, 0u);
  EXPECT_EQ(kept->models_shown, 1);
  EXPECT_EQ(kept->shown_file, sphereFile());
}

TEST_F(ViewerWindow, MissingFileIsAnErrorNotACrash) {
  ViewerOptions o = scripted(kOut + "/does_not_exist.exr", 2);
  auto report = runViewer(o);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.error().message.find("does_not_exist"), std::string::npos) << report.error().message;
}

// A scene (an MCGIM on a grid) is shown culled on the GPU: tiles are dropped (more with occlusion against the
// frame before's multisampled depth), none without culling, the 3D view is the same every way, and no validation
// message.
TEST_F(ViewerWindow, AGridSceneIsShownCulledAndUnculledAlike) {
  const std::string spot = std::string(MCGIM_TEST_DATA_DIR) + "/spot_8k.exr";
  struct Run {
    bool cull, occlusion;
  };
  const Run runs[3] = {{false, false}, {true, false}, {true, true}};
  RenderedImage shots[3];
  size_t drawn[3] = {};
  for (int k = 0; k < 3; ++k) {
    ViewerOptions o = scripted(spot, 4);
    o.grid = "4x3";
    o.cull = runs[k].cull;
    o.occlusion = runs[k].occlusion;
    o.screenshot = kOut + "/scene_" + std::to_string(k) + ".png";
    auto report = runViewer(o);
    ASSERT_TRUE(report) << report.error().message;
    EXPECT_EQ(report->validation_messages, 0u);
    EXPECT_EQ(report->scene_instances, 12u);
    EXPECT_EQ(report->culled, runs[k].cull);
    EXPECT_EQ(report->occlusion, runs[k].occlusion);
    EXPECT_GT(report->scene_tiles_drawn, 0u);
    drawn[k] = report->scene_tiles_drawn;
    if (!runs[k].cull) {
      EXPECT_EQ(report->scene_tiles_drawn, report->scene_tiles);
    }
    auto shot = readPng(o.screenshot);
    ASSERT_TRUE(shot);
    shots[k] = *shot;
    EXPECT_GT(viewStats(*shot).coverage, 0.02);
  }
  EXPECT_LT(drawn[1], drawn[0]);
  EXPECT_LE(drawn[2], drawn[1]);
  for (int k = 1; k < 3; ++k) {
    size_t differing = 0, pixels = 0;  // in the 3D view right of the panel (the panel's figures differ)
    for (int y = 0; y < shots[0].height; ++y)
      for (int x = 440; x < shots[0].width; ++x, ++pixels) {
        const Rgb a = pixel(shots[0], x, y), b = pixel(shots[k], x, y);
        differing += a.r != b.r || a.g != b.g || a.b != b.b;
      }
    EXPECT_LE(double(differing), 0.0005 * double(pixels)) << "run " << k;
  }
}

}  // namespace
}  // namespace mcgim
