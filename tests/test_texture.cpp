// Texture mapping with implicit MCGIM coordinates (Figure 10): the texture transfer and its seams,
// dilation and chart-respecting mip levels (GPU-free), and the engine's texture modes on lavapipe with the
// validation layers on: the textured spot MCGIM against the textured source spot drawn as an ordinary mesh
// from the same cameras (PSNR over the model's pixels, no seam), and pixel-diff goldens.
//
// Re-blessing goldens: MCGIM_BLESS=1 ./build-X/tests/test_texture --gtest_filter='*Golden*' (tests/golden/README.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "build.h"
#include "bvh.h"
#include "expand.h"
#include "gpu_fixture.h"
#include "gpu_texture.h"
#include "mcgim_file.h"
#include "metrics.h"
#include "parallel.h"
#include "reconstruct.h"
#include "renderer.h"
#include "synthetic.h"
#include "texture.h"
#include "viewer.h"
#include "x_display.h"

namespace mcgim {
namespace {

std::string asset(const std::string& name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }
std::string golden(const std::string& name) { return std::string(MCGIM_TEST_DATA_DIR) + "/../golden/" + name; }

// The spot MCGIM (64K samples, the whole builder pipeline) and its k = 8 texture, made once for the executable.
struct Spot {
  Mesh mesh;  // spot.glb with its embedded texture
  RgbaImage source_texture;
  GeometryImage image;
  RgbaImage texture;
  TextureReport report;
  std::string error;
};
const Spot& spot() {
  static const Spot built = [] {
    Spot s;
    auto mesh = loadMesh(asset("spot.glb"));
    if (!mesh) return s.error = mesh.error().message, s;
    s.mesh = std::move(*mesh);
    auto tex = loadSourceTexture(s.mesh);
    if (!tex) return s.error = tex.error().message, s;
    s.source_texture = std::move(*tex);
    BuildOptions o;
    o.pack.budget = 65536;
    o.optimize.regularize_iterations = 10;  // evener texels at the seams, as texture-demo builds (optimize.h)
    auto image = build(s.mesh, o);
    if (!image) return s.error = image.error().message, s;
    s.image = std::move(*image);
    auto texture = transferTexture(s.image, s.mesh, s.source_texture, TextureOptions{}, &s.report);
    if (!texture) return s.error = texture.error().message, s;
    s.texture = std::move(*texture);
    std::printf("spot MCGIM %dx%d, %u charts; texture %dx%d: %zu inside, %zu guard, %zu dilated texels, %.2f s\n",
                s.image.width, s.image.height, s.image.chart_count, s.texture.width, s.texture.height,
                s.report.inside_texels, s.report.guard_texels, s.report.dilated_texels, s.report.seconds);
    return s;
  }();
  return built;
}
#define REQUIRE_SPOT() ASSERT_TRUE(spot().error.empty()) << spot().error

const uint8_t* texel(const RgbaImage& t, int64_t x, int64_t y) {
  return &t.rgba[(size_t(y) * size_t(t.width) + size_t(x)) * 4];
}

// ---------------------------------------------------------------------------------------------------------
// GPU-free

TEST(TextureLayout, EachQuadOwnsAKPlusOneSquareBlockOfTexels) {
  REQUIRE_SPOT();
  const Spot& s = spot();
  const int k = TextureOptions{}.scale;
  EXPECT_EQ(s.texture.width, (s.image.width - 1) * k + 1);
  EXPECT_EQ(s.texture.height, (s.image.height - 1) * k + 1);
  auto scale = textureScaleFor(s.image, s.texture, "spot.png");
  ASSERT_TRUE(scale) << scale.error().message;
  EXPECT_EQ(*scale, k);
  RgbaImage off = s.texture;
  off.width -= 1;
  auto refused = textureScaleFor(s.image, off, "off.png");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::BadInput) << refused.error().message;
  EXPECT_NE(refused.error().message.find("off.png"), std::string::npos);
  // Grid points land on texel centres: sample (x, y) is texel (xk, yk).
  TextureMapping m = mcgimTextureMapping(k, s.texture.width, s.texture.height);
  for (int x : {0, 1, s.image.width - 1}) {
    double u = x * double(m.scale[0]) + m.offset[0];
    EXPECT_NEAR(u * s.texture.width - 0.5, double(x) * k, 1e-3);
  }
  for (int y : {0, 7, s.image.height - 1}) {
    double v = y * double(m.scale[1]) + m.offset[1];
    EXPECT_NEAR(v * s.texture.height - 0.5, double(y) * k, 1e-3);
  }
  // Coverage: exactly the texels of non-degenerate §3 triangles are inside; a texel at a sample no triangle uses,
  // or only triangles with two corners at one position (§4.5 cut-nodes, never drawn), is not.
  Reconstruction r = reconstruct(s.image);
  std::vector<uint8_t> used(s.image.size(), 0);
  size_t degenerate = 0;
  for (const Face& f : r.triangles) {
    if (degenerateTriangle(s.image, f)) {
      ++degenerate;
      continue;
    }
    for (uint32_t v : f) used[v] = 1;
  }
  EXPECT_GT(degenerate, 0u) << "spot's MCGIM has zippered cut-nodes";
  EXPECT_EQ(degenerate, measureReconstruction(s.image).degenerate_triangles);
  for (size_t i = 0; i < s.image.size(); ++i) {
    int64_t x = int64_t(i % size_t(s.image.width)) * k, y = int64_t(i / size_t(s.image.width)) * k;
    EXPECT_EQ(texel(s.texture, x, y)[3] == kTexelInside, used[i] != 0) << "sample " << i;
  }
  EXPECT_GT(s.report.guard_texels, 0u);
  EXPECT_GT(s.report.dilated_texels, 0u);
}

// A texel at a sample takes the source texture through the source UVs at the sample's closest source point.
TEST(TextureTransfer, SampleTexelsTakeTheSourceColourAtTheClosestPoint) {
  REQUIRE_SPOT();
  const Spot& s = spot();
  const int k = TextureOptions{}.scale;
  Bvh bvh = buildBvh(s.mesh.positions, s.mesh.faces);
  size_t checked = 0;
  for (size_t i = 0; i < s.image.size(); i += 97) {
    int64_t x = int64_t(i % size_t(s.image.width)) * k, y = int64_t(i / size_t(s.image.width)) * k;
    const uint8_t* t = texel(s.texture, x, y);
    if (t[3] != kTexelInside) continue;
    const Float3& p = s.image.position[i];
    ClosestPoint cp = closestPoint(bvh, {p[0], p[1], p[2]});
    ASSERT_NE(cp.face, Topology::kNone);
    const Vec2* uv = &s.mesh.corner_uvs[size_t(cp.face) * 3];
    auto c = sampleBilinear(s.source_texture, uv[0] * (1 - cp.u - cp.v) + uv[1] * cp.u + uv[2] * cp.v);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(t[ch], c[size_t(ch)], 0.5 + 1e-9) << "sample " << i;
    ++checked;
  }
  EXPECT_GT(checked, 200u);
}

// §4.5: unified samples share positions, so the texels of two charts' boundary edges between the same two
// positions (k + 1 texels each, read from the canonical endpoint) are bit-identical.
TEST(TextureTransfer, ZipperedBoundaryTexelsMatchOnBothSides) {
  REQUIRE_SPOT();
  const Spot& s = spot();
  const int k = TextureOptions{}.scale;
  Reconstruction r = reconstruct(s.image);
  std::map<std::pair<uint32_t, uint32_t>, int> edge_use;
  for (const Face& f : r.triangles)
    for (int c = 0; c < 3; ++c) {
      uint32_t a = f[size_t(c)], b = f[size_t(c + 1) % 3];
      ++edge_use[{std::min(a, b), std::max(a, b)}];
    }
  using Key = std::pair<Float3, Float3>;
  std::map<Key, std::vector<std::pair<uint32_t, std::vector<uint8_t>>>> sides;  // chart, texel colours
  const uint32_t w = uint32_t(s.image.width);
  for (const auto& [edge, uses] : edge_use) {
    if (uses != 1) continue;
    uint32_t a = edge.first, b = edge.second;
    Float3 pa = s.image.position[a], pb = s.image.position[b];
    if (pa == pb) continue;  // degenerate: one point
    if (pb < pa) std::swap(a, b), std::swap(pa, pb);
    int64_t ax = a % w, ay = a / w, bx = b % w, by = b / w;
    std::vector<uint8_t> colours;
    for (int m = 0; m <= k; ++m) {
      const uint8_t* t = texel(s.texture, ax * k + m * (bx - ax), ay * k + m * (by - ay));
      colours.insert(colours.end(), t, t + 3);
    }
    sides[{pa, pb}].push_back({s.image.chart[a], colours});
  }
  size_t pairs = 0;
  for (const auto& [key, list] : sides)
    for (size_t i = 1; i < list.size(); ++i) {
      if (list[i].first == list[0].first) continue;
      ++pairs;
      EXPECT_EQ(list[i].second, list[0].second)
          << "boundary edge texels differ between charts " << list[0].first << " and " << list[i].first;
    }
  std::printf("%zu zippered boundary edge pairs compared\n", pairs);
  EXPECT_GT(pairs, 100u);
}

// A picture whose covered texels are red and uncovered ones blue garbage (odd sizes: fractional footprints).
RgbaImage redIsland(int w, int h) {
  RgbaImage im;
  im.width = w;
  im.height = h;
  im.rgba.resize(im.size() * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &im.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4];
      bool covered =
          (x - w / 3) * (x - w / 3) + (y - h / 2) * (y - h / 2) < (w / 5) * (w / 5) || (x == w - 2 && y == 1);
      p[0] = covered ? 255 : 0;
      p[1] = 0;
      p[2] = covered ? 0 : 255;
      p[3] = covered ? kTexelInside : 0;
    }
  return im;
}

TEST(TextureMips, DilationFillsEveryUncoveredTexelFromCoveredOnes) {
  RgbaImage im = redIsland(37, 23);
  dilateTexture(im);
  for (size_t i = 0; i < im.size(); ++i) {
    EXPECT_EQ(im.rgba[i * 4 + 0], 255) << i;
    EXPECT_EQ(im.rgba[i * 4 + 2], 0) << i;
  }
  RgbaImage none = redIsland(9, 9);
  for (size_t i = 0; i < none.size(); ++i) none.rgba[i * 4 + 3] = 0;
  RgbaImage before = none;
  dilateTexture(none);  // nothing covered: unchanged, no crash
  EXPECT_EQ(none.rgba, before.rgba);
}

TEST(TextureMips, LevelsAreCoverageWeightedAndNeverReadDilatedTexels) {
  RgbaImage im = redIsland(75, 41);
  std::vector<RgbaImage> levels = mcgimMipChain(im);
  ASSERT_GE(levels.size(), 7u);
  for (size_t l = 1; l < levels.size(); ++l) {
    EXPECT_EQ(levels[l].width, std::max(1, levels[l - 1].width / 2));
    EXPECT_EQ(levels[l].height, std::max(1, levels[l - 1].height / 2));
    for (size_t i = 0; i < levels[l].size(); ++i) {
      const uint8_t* p = &levels[l].rgba[i * 4];
      ASSERT_EQ(p[0], 255) << "level " << l << " texel " << i;
      ASSERT_EQ(p[2], 0) << "level " << l << " texel " << i;
    }
  }
  EXPECT_EQ(levels.back().width, 1);
  EXPECT_EQ(levels.back().height, 1);
  EXPECT_GT(levels.back().rgba[3], 0);  // some coverage reaches the last level
  // The plain chain of the same picture does blend the blue texels in (so the check above can fail).
  std::vector<RgbaImage> plain = plainMipChain(im);
  EXPECT_LT(plain.back().rgba[0], 255);
  EXPECT_GT(plain.back().rgba[2], 0);
  EXPECT_EQ(mcgimMipChain(im, 3).size(), 3u);
}

TEST(TextureTransfer, ObjAndGlbUvConventionsGiveTheSameColours) {
  auto obj = loadMesh(asset("spot.obj"));
  auto glb = loadMesh(asset("spot.glb"));
  ASSERT_TRUE(obj && glb);
  if (obj->texture_path.empty()) obj->texture_path = asset("spot_texture.png");  // spot.obj names no material
  EXPECT_TRUE(sourceUvFlipsV(*obj));
  EXPECT_FALSE(sourceUvFlipsV(*glb));
  auto obj_tex = loadSourceTexture(*obj);
  auto glb_tex = loadSourceTexture(*glb);
  ASSERT_TRUE(obj_tex) << obj_tex.error().message;
  ASSERT_TRUE(glb_tex) << glb_tex.error().message;
  Bvh bvh = buildBvh(obj->positions, obj->faces);
  AreaTable table = areaTable(*glb);
  double total = 0;
  std::vector<SurfacePoint> points = sampleSurface(*glb, table, 400, 5);
  for (const SurfacePoint& sp : points) {
    const Vec2* g = &glb->corner_uvs[size_t(sp.face) * 3];
    auto a = sampleBilinear(*glb_tex, g[0] * (1 - sp.u - sp.v) + g[1] * sp.u + g[2] * sp.v);
    ClosestPoint cp = closestPoint(bvh, surfacePosition(*glb, sp));
    const Vec2* o = &obj->corner_uvs[size_t(cp.face) * 3];
    auto b = sampleBilinear(*obj_tex, o[0] * (1 - cp.u - cp.v) + o[1] * cp.u + o[2] * cp.v);
    for (int c = 0; c < 3; ++c) total += std::abs(a[size_t(c)] - b[size_t(c)]);
  }
  EXPECT_LT(total / (3.0 * double(points.size())), 2.0) << "mean channel difference of the two conventions";
}

TEST(TextureTransfer, BadInputIsRefusedWithOneLineErrors) {
  GeometryImage torus = syntheticTorus(12, 8, 2);
  Mesh none;
  RgbaImage no_image;
  TextureOptions o;
  o.scale = 0;
  auto zero = transferTexture(torus, none, no_image, o);
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().code, ErrorCode::BadUsage);
  o.scale = 4;
  auto no_source = transferTexture(torus, none, no_image, o);
  ASSERT_FALSE(no_source);
  EXPECT_EQ(no_source.error().code, ErrorCode::BadInput);
  o.signal = TextureSignal::Checker;
  auto checker = transferTexture(torus, none, no_image, o);  // needs no source
  ASSERT_TRUE(checker) << checker.error().message;
  EXPECT_EQ(checker->width, (torus.width - 1) * 4 + 1);
  o.scale = kMaxTextureDimension;
  auto huge = transferTexture(torus, none, no_image, o);
  ASSERT_FALSE(huge);
  EXPECT_EQ(huge.error().code, ErrorCode::BadUsage);
  Mesh no_uvs = reconstructionMesh(torus, true);
  o.scale = 2;
  o.signal = TextureSignal::Source;
  auto without_uvs = transferTexture(torus, no_uvs, no_image, o);
  ASSERT_FALSE(without_uvs);
  EXPECT_EQ(without_uvs.error().code, ErrorCode::BadInput);
  o.signal = TextureSignal::Normals;
  EXPECT_TRUE(transferTexture(torus, no_uvs, no_image, o));
  auto no_texture = loadSourceTexture(no_uvs);
  ASSERT_FALSE(no_texture);
  EXPECT_EQ(no_texture.error().message.find('\n'), std::string::npos);
  EXPECT_FALSE(parseTextureSignal("plaid"));
  for (TextureSignal sig : {TextureSignal::Source, TextureSignal::Checker, TextureSignal::Normals})
    EXPECT_EQ(*parseTextureSignal(textureSignalName(sig)), sig);
  EXPECT_EQ(transferTexture(makeGeometryImage(3, 3), none, no_image, o).error().code, ErrorCode::BadInput);
}

TEST(TextureTransfer, DeterministicForAnyThreadCount) {
  GeometryImage torus = syntheticTorus(20, 10, 3);
  Mesh surface = reconstructionMesh(torus, false);
  TextureOptions o;
  o.signal = TextureSignal::Normals;
  o.scale = 4;
  auto one = [&] {
    ThreadLimit limit(1);
    return transferTexture(torus, surface, {}, o);
  }();
  auto three = [&] {
    ThreadLimit limit(3);
    return transferTexture(torus, surface, {}, o);
  }();
  ASSERT_TRUE(one && three);
  EXPECT_EQ(one->rgba, three->rgba);
}

// ---------------------------------------------------------------------------------------------------------
// GPU (lavapipe, validation on: every test must add no validation message)

class TextureRender : public test::GpuTest {};

bool isBackground(const RenderedImage& im, size_t i) {
  // The clear colour of recordBeginRendering (0.16, 0.17, 0.20) in UNORM8.
  const uint8_t* p = &im.rgba[i * 4];
  return p[0] == 41 && p[1] == 43 && p[2] == 51;
}

// Sample indices as colours at the sample resolution (scale 1, nearest texel): the sample nearest to each
// pixel's grid point, so each pixel knows its chart and its 3D sample position.
RgbaImage sampleIdTexture(const GeometryImage& image) {
  RgbaImage t;
  t.width = image.width;
  t.height = image.height;
  t.rgba.assign(t.size() * 4, 0);
  for (size_t i = 0; i < image.size(); ++i) {
    t.rgba[i * 4 + 0] = uint8_t(i);
    t.rgba[i * 4 + 1] = uint8_t(i >> 8);
    t.rgba[i * 4 + 2] = uint8_t(i >> 16);
    t.rgba[i * 4 + 3] = 255;
  }
  return t;
}

// Per pixel of a sample-id render: the chart of the MCGIM there, kUndefinedChart for the background or an
// undefined nearest sample.
struct PixelCharts {
  std::vector<uint32_t> chart;
  std::vector<Vec3> position;
};
PixelCharts decodeSampleIds(const RenderedImage& ids, const GeometryImage& image) {
  PixelCharts pc;
  pc.chart.assign(size_t(ids.width) * size_t(ids.height), kUndefinedChart);
  pc.position.resize(pc.chart.size());
  for (size_t p = 0; p < pc.chart.size(); ++p) {
    if (isBackground(ids, p)) continue;
    size_t i = size_t(ids.rgba[p * 4]) | size_t(ids.rgba[p * 4 + 1]) << 8 | size_t(ids.rgba[p * 4 + 2]) << 16;
    if (i >= image.size() || !image.defined(i)) continue;
    pc.chart[p] = image.chart[i];
    pc.position[p] = {image.position[i][0], image.position[i][1], image.position[i][2]};
  }
  return pc;
}

struct PixelErrors {
  double psnr = 0;  // over the model's pixels
  double boundary_mse = 0, interior_mse = 0;
  size_t model_pixels = 0, boundary_pixels = 0;
};

// Model pixels: covered in both renders and not next to the background in either (silhouettes move by
// sub-pixel amounts between the two surfaces); `cover_a` / `cover_b` (default: a, b) are the renders whose
// background decides it, one sample a pixel, so that supersampled renders compare on the same pixels. Boundary
// pixels: model pixels whose 3×3 neighbourhood in the MCGIM's chart-id render holds another chart's colour.
PixelErrors compareRenders(const RenderedImage& a, const RenderedImage& b, const PixelCharts& charts,
                           double seam_distance, RenderedImage* heat = nullptr, const RenderedImage* cover_a = nullptr,
                           const RenderedImage* cover_b = nullptr) {
  if (!cover_a) cover_a = &a;
  if (!cover_b) cover_b = &b;
  const int margin = 1;
  const int w = a.width, h = a.height;
  if (heat) {
    *heat = a;
    std::fill(heat->rgba.begin(), heat->rgba.end(), uint8_t(0));
  }
  auto model = [&](int x, int y) {
    for (int dy = -margin; dy <= margin; ++dy)
      for (int dx = -margin; dx <= margin; ++dx) {
        int nx = std::clamp(x + dx, 0, w - 1), ny = std::clamp(y + dy, 0, h - 1);
        size_t j = size_t(ny) * size_t(w) + size_t(nx);
        if (isBackground(*cover_a, j) || isBackground(*cover_b, j) || charts.chart[j] == kUndefinedChart) return false;
      }
    return true;
  };
  PixelErrors e;
  double total = 0, boundary = 0, interior = 0;
  size_t interior_n = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!model(x, y)) continue;
      size_t i = size_t(y) * size_t(w) + size_t(x);
      double se = 0;
      for (int c = 0; c < 3; ++c) se += std::pow(double(a.rgba[i * 4 + size_t(c)]) - b.rgba[i * 4 + size_t(c)], 2);
      se /= 3;
      // A chart boundary where a neighbour shows another chart at a nearby surface point; where it is far
      // (an occlusion contour, whose error is the silhouette's, not the seam's) the pixel counts for neither.
      bool on_boundary = false, contour = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          size_t j = size_t(std::clamp(y + dy, 0, h - 1)) * size_t(w) + size_t(std::clamp(x + dx, 0, w - 1));
          if (length(charts.position[j] - charts.position[i]) > seam_distance)
            contour = true;
          else if (charts.chart[j] != charts.chart[i])
            on_boundary = true;
        }
      if (contour) continue;
      total += se;
      ++e.model_pixels;
      if (heat) {
        uint8_t v = uint8_t(std::min(255.0, 4 * std::sqrt(se)));
        heat->rgba[i * 4 + 0] = v;
        heat->rgba[i * 4 + 1] = on_boundary ? 128 : v;
        heat->rgba[i * 4 + 2] = v;
        heat->rgba[i * 4 + 3] = 255;
      }
      if (on_boundary) {
        boundary += se;
        ++e.boundary_pixels;
      } else {
        interior += se;
        ++interior_n;
      }
    }
  double mse = total / double(std::max<size_t>(e.model_pixels, 1));
  e.psnr = 10 * std::log10(255.0 * 255.0 / std::max(mse, 1e-12));
  e.boundary_mse = boundary / double(std::max<size_t>(e.boundary_pixels, 1));
  e.interior_mse = interior / double(std::max<size_t>(interior_n, 1));
  return e;
}

Result<RenderedImage> draw(Engine& engine, RenderTarget& target, const DrawInput& input, RenderMode mode,
                           const Camera& camera) {
  return renderToImage(*engine.device, *engine.render, target, input, mode, camera);
}

void saveOutput(const RenderedImage& im, const std::string& name) {
  (void)writePng(im, std::string(MCGIM_TEST_OUTPUT_DIR) + "/" + name);
}

struct ViewErrors {
  PixelErrors texture, geometry;
  PixelErrors trilinear;     // both textures with TextureFilter::Trilinear (one tap a pixel)
  PixelErrors supersampled;  // both textures anisotropic, kSupersample² samples a pixel (RenderTarget)
  // With `decompose` (kFootprintSamples² samples a pixel, each texture-filtered over 1/kFootprintSamples of the
  // pixel: the pixel's footprint integrated): the two surfaces' integrated colours against each other.
  PixelErrors footprint;
};
constexpr uint32_t kSupersample = 2;
constexpr uint32_t kFootprintSamples = 8;

// What renderViews draws with: the spot MCGIM with the texture under test, the textured source mesh, the
// sample-id texture, the render targets and the draw inputs (members in the order they are made).
struct ViewScene {
  std::unique_ptr<GpuMcgim> gpu;
  std::unique_ptr<GpuTexture> mcgim_texture;
  std::unique_ptr<GpuTexturedMesh> mesh;
  std::unique_ptr<GpuTexture> source_texture;
  std::unique_ptr<RenderTarget> target;               // one sample a pixel
  std::unique_ptr<RenderTarget> supersampled_target;  // kSupersample²
  std::unique_ptr<RenderTarget> footprint_target;     // kFootprintSamples², with `decompose` only
  std::unique_ptr<GpuTexture> id_texture;             // sampleIdTexture, nearest
  DrawInput mcgim_input, id_input, source_input;
  // The same textures with one trilinear tap a pixel (TextureFilter::Trilinear: the same sampler).
  DrawInput mcgim_trilinear_input, source_trilinear_input;
};
constexpr uint32_t kViewSize = 512;  // each render is kViewSize × kViewSize

// Uploads and expands spot().image with `texture` as its k× texture, the source mesh with its own, and makes the
// targets (the footprint one with `decompose`); fatal failures when any step fails.
void createViewScene(Engine* engine_, const RgbaImage& texture, bool decompose, ViewScene& scene) {
  const Spot& s = spot();
  Device& device = *engine_->device;
  auto gpu = uploadMcgim(device, *engine_->expand, s.image);
  ASSERT_TRUE(gpu) << gpu.error().message;
  scene.gpu = std::move(*gpu);
  ASSERT_TRUE(expand(device, *engine_->expand, *scene.gpu));
  auto mcgim_texture = uploadTexture(device, *engine_->render, mcgimMipChain(texture), TextureAddress::Clamp);
  ASSERT_TRUE(mcgim_texture) << mcgim_texture.error().message;
  scene.mcgim_texture = std::move(*mcgim_texture);
  auto mesh = uploadTexturedMesh(device, s.mesh);
  ASSERT_TRUE(mesh) << mesh.error().message;
  scene.mesh = std::move(*mesh);
  auto source_texture =
      uploadTexture(device, *engine_->render, plainMipChain(s.source_texture), TextureAddress::Repeat);
  ASSERT_TRUE(source_texture) << source_texture.error().message;
  scene.source_texture = std::move(*source_texture);
  auto target = createRenderTarget(device, kViewSize, kViewSize);
  ASSERT_TRUE(target);
  scene.target = std::move(*target);
  auto supersampled_target = createRenderTarget(device, kViewSize, kViewSize, kSupersample);
  ASSERT_TRUE(supersampled_target) << supersampled_target.error().message;
  scene.supersampled_target = std::move(*supersampled_target);
  if (decompose) {
    auto t = createRenderTarget(device, kViewSize, kViewSize, kFootprintSamples);
    ASSERT_TRUE(t) << t.error().message;
    scene.footprint_target = std::move(*t);
  }
  auto id_texture = uploadTexture(device, *engine_->render, {sampleIdTexture(s.image)}, TextureAddress::Clamp,
                                  TextureFilter::Nearest);
  ASSERT_TRUE(id_texture) << id_texture.error().message;
  scene.id_texture = std::move(*id_texture);
  scene.mcgim_input = texturedDrawInput(*scene.gpu, *scene.mcgim_texture, TextureOptions{}.scale);
  scene.id_input = texturedDrawInput(*scene.gpu, *scene.id_texture, 1);
  scene.source_input = texturedDrawInput(*scene.mesh, *scene.source_texture);
  scene.mcgim_trilinear_input = scene.mcgim_input;
  scene.source_trilinear_input = scene.source_input;
  scene.mcgim_trilinear_input.max_anisotropy = scene.source_trilinear_input.max_anisotropy = 1;
}

// Neighbouring pixels farther apart than this, four mean edge lengths of `image`'s reconstruction, lie across an
// occlusion contour.
double seamDistance(const GeometryImage& image) {
  double edge_sum = 0;
  size_t edges = 0;
  for (const Face& f : reconstruct(image).triangles)
    for (int c = 0; c < 3; ++c) {
      const Float3 &p = image.position[f[size_t(c)]], &q = image.position[f[size_t(c + 1) % 3]];
      edge_sum += length(Vec3{p[0] - q[0], p[1] - q[1], p[2] - q[2]});
      ++edges;
    }
  return 4 * edge_sum / double(edges);
}

double boundaryRatio(const PixelErrors& e) { return e.boundary_mse / e.interior_mse; }

// The figures of one view: the unlit texture's (with the lit and trilinear PSNRs), the geometry's ratio, the
// supersampled renders'.
void printViewErrors(const std::string& prefix, double yaw, double pitch, const ViewErrors& v, const PixelErrors& lit) {
  const PixelErrors& e = v.texture;
  std::printf(
      "%s view %4.0f,%4.0f: PSNR %.2f dB over %zu pixels (lit %.2f dB, trilinear %.2f dB); boundary MSE "
      "%.2f over %zu pixels, interior MSE %.2f, ratio %.2f (trilinear %.2f); geometry (normals) ratio %.2f\n",
      prefix.c_str(), yaw, pitch, e.psnr, e.model_pixels, lit.psnr, v.trilinear.psnr, e.boundary_mse, e.boundary_pixels,
      e.interior_mse, boundaryRatio(e), boundaryRatio(v.trilinear), boundaryRatio(v.geometry));
  std::printf("  supersampled %ux%u: PSNR %.2f dB; boundary MSE %.3f, interior MSE %.3f, ratio %.2f\n", kSupersample,
              kSupersample, v.supersampled.psnr, v.supersampled.boundary_mse, v.supersampled.interior_mse,
              boundaryRatio(v.supersampled));
}

// The footprint renders from `camera` (kFootprintSamples² samples a pixel) against each other into v.footprint,
// and each one-sample render `a` (MCGIM), `b` (source) against its own integrated colours, printed: where the
// one-sample error comes from. All on the model pixels of `a` and `b`.
void compareFootprints(Engine* engine_, const ViewScene& scene, const Camera& camera, const PixelCharts& charts,
                       double seam_distance, const RenderedImage& a, const RenderedImage& b, ViewErrors& v) {
  auto fa = draw(*engine_, *scene.footprint_target, scene.mcgim_input, RenderMode::TextureUnlit, camera);
  auto fb = draw(*engine_, *scene.footprint_target, scene.source_input, RenderMode::TextureUnlit, camera);
  ASSERT_TRUE(fa && fb);
  v.footprint = compareRenders(*fa, *fb, charts, seam_distance, nullptr, &a, &b);
  const PixelErrors mcgim_filter = compareRenders(a, *fa, charts, seam_distance, nullptr, &a, &b);
  const PixelErrors source_filter = compareRenders(b, *fb, charts, seam_distance, nullptr, &a, &b);
  std::printf(
      "  footprint %ux%u: MCGIM against source: PSNR %.2f dB, ratio %.2f; one sample against its own: "
      "MCGIM ratio %.2f (boundary MSE %.2f), source ratio %.2f (boundary MSE %.2f)\n",
      kFootprintSamples, kFootprintSamples, v.footprint.psnr, boundaryRatio(v.footprint), boundaryRatio(mcgim_filter),
      mcgim_filter.boundary_mse, boundaryRatio(source_filter), source_filter.boundary_mse);
}

// One view of `scene` from yaw, pitch (degrees): every render compared (printed), saved as
// PREFIX_*_YAW_PITCH.png, and appended to `results`.
void renderView(Engine* engine_, const ViewScene& scene, double yaw, double pitch, double seam_distance,
                const std::string& prefix, bool decompose, std::vector<ViewErrors>& results) {
  CameraOptions co;
  co.yaw_deg = yaw;
  co.pitch_deg = pitch;
  Camera camera = frameBox(scene.gpu->bounds, 1.0, co);
  RenderTarget& target = *scene.target;
  auto a = draw(*engine_, target, scene.mcgim_input, RenderMode::TextureUnlit, camera);
  auto b = draw(*engine_, target, scene.source_input, RenderMode::TextureUnlit, camera);
  auto ids = draw(*engine_, target, scene.id_input, RenderMode::TextureUnlit, camera);
  auto lit_a = draw(*engine_, target, scene.mcgim_input, RenderMode::Texture, camera);
  auto lit_b = draw(*engine_, target, scene.source_input, RenderMode::Texture, camera);
  auto tri_a = draw(*engine_, target, scene.mcgim_trilinear_input, RenderMode::TextureUnlit, camera);
  auto tri_b = draw(*engine_, target, scene.source_trilinear_input, RenderMode::TextureUnlit, camera);
  auto ss_a = draw(*engine_, *scene.supersampled_target, scene.mcgim_input, RenderMode::TextureUnlit, camera);
  auto ss_b = draw(*engine_, *scene.supersampled_target, scene.source_input, RenderMode::TextureUnlit, camera);
  ASSERT_TRUE(a && b && ids && lit_a && lit_b && tri_a && tri_b && ss_a && ss_b);
  ASSERT_EQ(ss_a->width, a->width);
  const PixelCharts charts = decodeSampleIds(*ids, spot().image);
  // The geometry's own error at the same pixels: both surfaces in the normals mode (n·0.5 + 0.5).
  const DrawInput plain_source{scene.mesh->vertices.buffer, scene.mesh->indices.buffer, scene.mesh->index_count, 1,
                               VK_NULL_HANDLE};
  auto na = draw(*engine_, target, drawInput(*scene.gpu), RenderMode::Normals, camera);
  auto nb = draw(*engine_, target, plain_source, RenderMode::Normals, camera);
  ASSERT_TRUE(na && nb);
  ViewErrors v;
  v.geometry = compareRenders(*na, *nb, charts, seam_distance);
  RenderedImage heat;
  v.texture = compareRenders(*a, *b, charts, seam_distance, &heat);
  PixelErrors lit = compareRenders(*lit_a, *lit_b, charts, seam_distance);
  v.trilinear = compareRenders(*tri_a, *tri_b, charts, seam_distance);
  // Supersampled renders compare on the one-sample renders' model pixels.
  v.supersampled = compareRenders(*ss_a, *ss_b, charts, seam_distance, nullptr, &*a, &*b);
  printViewErrors(prefix, yaw, pitch, v, lit);
  if (decompose) {
    ASSERT_NO_FATAL_FAILURE(compareFootprints(engine_, scene, camera, charts, seam_distance, *a, *b, v));
  }
  std::string tag = std::to_string(int(yaw)) + "_" + std::to_string(int(pitch));
  saveOutput(*a, prefix + "_mcgim_texture_" + tag + ".png");
  saveOutput(*b, prefix + "_source_texture_" + tag + ".png");
  saveOutput(*ss_a, prefix + "_mcgim_texture_supersampled_" + tag + ".png");
  saveOutput(heat, prefix + "_texture_error_" + tag + ".png");
  EXPECT_GT(v.texture.model_pixels, size_t(kViewSize) * kViewSize / 8) << "the model fills the view";
  EXPECT_GT(v.texture.boundary_pixels, 1000u);
  results.push_back(v);
}

// The spot views with `texture` as the MCGIM's (spot().texture or a defective copy); renders go to
// MCGIM_TEST_OUTPUT_DIR as PREFIX_*_YAW_PITCH.png.
void renderViews(Engine* engine_, const RgbaImage& texture, const std::string& prefix, bool decompose,
                 std::vector<ViewErrors>& results) {
  ViewScene scene;
  ASSERT_NO_FATAL_FAILURE(createViewScene(engine_, texture, decompose, scene));
  const double seam_distance = seamDistance(spot().image);
  const std::pair<double, double> views[] = {{30, 20}, {120, 10}, {210, 35}, {300, -20}};
  for (auto [yaw, pitch] : views)
    ASSERT_NO_FATAL_FAILURE(renderView(engine_, scene, yaw, pitch, seam_distance, prefix, decompose, results));
}

// A seam of `levels` in the texture: the inside texels next to a non-inside one (each chart's outer ring) shifted by
// ±levels, the sign alternating in 8×8 texel blocks, as mismatched colours on the two sides of a boundary would be.
RgbaImage withBoundaryRingSeam(const RgbaImage& texture, int levels) {
  RgbaImage out = texture;
  const int w = texture.width, h = texture.height;
  auto inside = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h &&
           texture.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4 + 3] == kTexelInside;
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!inside(x, y)) continue;
      bool ring = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) ring = ring || !inside(x + dx, y + dy);
      if (!ring) continue;
      const int shift = (x / 8 + y / 8) % 2 ? levels : -levels;
      uint8_t* t = &out.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4];
      for (int c = 0; c < 3; ++c) t[c] = uint8_t(std::clamp(int(t[c]) + shift, 0, 255));
    }
  return out;
}

// The acceptance test of texture mapping: the textured MCGIM (implicit coordinates) against the textured source (its
// own mesh and UVs), both through the engine, from the same four cameras, 512×512, unlit (the signal alone; the lit
// figure is printed). Chart boundary pixels: the sample-id render shows another chart within a pixel, at a
// nearby surface point (occlusion contours count for neither set).
const std::vector<ViewErrors>& spotViews(Engine* engine) {
  static std::vector<ViewErrors> results;
  if (results.empty()) renderViews(engine, spot().texture, "spot", true, results);
  return results;
}

TEST_F(TextureRender, TexturedSpotMatchesTheTexturedSourceAbove30dB) {
  REQUIRE_SPOT();
  const auto& views = spotViews(engine_);
  ASSERT_EQ(views.size(), 4u);
  for (size_t v = 0; v < views.size(); ++v) EXPECT_GE(views[v].texture.psnr, 30.0) << "view " << v;
}

// Anisotropic filtering (the default) blurs each pixel over its footprint on the surface, so the MCGIM's charts and
// the source's own UVs, stretched differently, filter alike: closer to the source than one trilinear tap a pixel
// (whose blur follows the major axis of the footprint in each parametrization's texels).
TEST_F(TextureRender, AnisotropicFilteringMatchesTheSourceCloserThanTrilinear) {
  REQUIRE_SPOT();
  const auto& views = spotViews(engine_);
  ASSERT_EQ(views.size(), 4u);
  for (size_t v = 0; v < views.size(); ++v)
    EXPECT_GE(views[v].texture.psnr, views[v].trilinear.psnr + 3) << "view " << v;
}

// The texture adds no seam of its own: its error at chart boundaries, relative to the interior, stays below that
// of the MCGIM's geometry (its normals against the source's, same pixels). Mismatched boundary texels, bleeding
// across the atlas gutters or mips that mix charts would raise the texture's ratio above the geometry's.
TEST_F(TextureRender, TextureSeamErrorStaysBelowTheGeometrysOwn) {
  REQUIRE_SPOT();
  const auto& views = spotViews(engine_);
  ASSERT_EQ(views.size(), 4u);
  for (size_t v = 0; v < views.size(); ++v) {
    const PixelErrors &t = views[v].texture, &g = views[v].geometry;
    EXPECT_LE(t.boundary_mse / t.interior_mse, g.boundary_mse / g.interior_mse) << "view " << v;
  }
}

// The seam criterion, boundary error <= 1.5x interior, on antialiased renders (kSupersample² samples a
// pixel, as `mcgim render --supersample 2` draws) and on the integrated footprint (kFootprintSamples²). With one
// sample a pixel the ratios are 1.64 / 0.95 / 0.45 / 1.34 (lavapipe, spot 64K, k = 8), and the footprint shows why
// view 30,20 exceeds 1.5 there: the two surfaces' integrated colours differ alike at boundary and interior pixels
// (ratio 1.05), while each one-sample render strays from its own integrated colours about twice as much at that
// view's boundary pixels as inside (MCGIM 2.2, the source mesh through its own UVs 2.1): the excess is the
// one-sample filter's at those pixels (sharp spot edges, where the two textures sit at different LODs), and the
// source mesh has it too. Built without §4.6's regularization (above: 10 iterations) the supersampled ratios are
// 1.68 / 1.77 / 2.48 / 0.92.
TEST_F(TextureRender, ChartBoundaryErrorIsAtMostOneAndAHalfTimesTheInterior) {
  REQUIRE_SPOT();
  const auto& views = spotViews(engine_);
  ASSERT_EQ(views.size(), 4u);
  for (size_t v = 0; v < views.size(); ++v) {
    EXPECT_LE(views[v].supersampled.boundary_mse, 1.5 * views[v].supersampled.interior_mse) << "seam, view " << v;
    EXPECT_LE(views[v].footprint.boundary_mse, 1.5 * views[v].footprint.interior_mse) << "seam, view " << v;
    EXPECT_GE(views[v].supersampled.psnr, views[v].texture.psnr) << "antialiasing, view " << v;
  }
}

// The criterion sees a seam: colours off by ±4 levels in each chart's outermost ring of texels (what two charts
// sampling a boundary at different points would give) raise the supersampled ratio above 1.5 in every view.
TEST_F(TextureRender, SeamCriterionDetectsAFourLevelSeamAtTheChartBoundaries) {
  REQUIRE_SPOT();
  std::vector<ViewErrors> seamed;
  renderViews(engine_, withBoundaryRingSeam(spot().texture, 4), "seamed", false, seamed);
  ASSERT_EQ(seamed.size(), 4u);
  for (size_t v = 0; v < seamed.size(); ++v)
    EXPECT_GT(seamed[v].supersampled.boundary_mse, 1.5 * seamed[v].supersampled.interior_mse) << "view " << v;
}

// The same through renderMcgim (RenderOptions::texture), as `mcgim render --mode texture` draws it.
TEST_F(TextureRender, RenderMcgimDrawsTheTextureModesAndRefusesAMissingTexture) {
  REQUIRE_SPOT();
  const Spot& s = spot();
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.mode = RenderMode::Texture;
  auto missing = renderMcgim(*engine_, s.image, o);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::BadUsage);
  std::vector<RgbaImage> levels = mcgimMipChain(s.texture);
  std::vector<RgbaImage> wrong = mcgimMipChain(redIsland(40, 30));
  o.texture = &wrong;
  auto mismatched = renderMcgim(*engine_, s.image, o);
  ASSERT_FALSE(mismatched);
  EXPECT_EQ(mismatched.error().code, ErrorCode::BadInput);
  o.texture = &levels;
  auto textured = renderMcgim(*engine_, s.image, o);
  ASSERT_TRUE(textured) << textured.error().message;
  o.mode = RenderMode::Shaded;
  auto shaded = renderMcgim(*engine_, s.image, o);
  ASSERT_TRUE(shaded);
  EXPECT_NE(textured->rgba, shaded->rgba);
  EXPECT_TRUE(parseRenderMode("texture") && parseRenderMode("texture-unlit"));
  // RenderOptions::texture_filter reaches the sampler and the shader: the three filters draw different pictures.
  o.mode = RenderMode::Texture;
  std::vector<std::vector<uint8_t>> pictures;
  for (TextureFilter f : {TextureFilter::Anisotropic, TextureFilter::Trilinear, TextureFilter::Nearest}) {
    o.texture_filter = f;
    auto filtered = renderMcgim(*engine_, s.image, o);
    ASSERT_TRUE(filtered) << filtered.error().message;
    pictures.push_back(filtered->rgba);
  }
  EXPECT_EQ(pictures[0], textured->rgba);
  EXPECT_NE(pictures[0], pictures[1]);
  EXPECT_NE(pictures[1], pictures[2]);
  EXPECT_TRUE(parseTextureFilter("anisotropic") && parseTextureFilter("trilinear") && parseTextureFilter("nearest"));
  auto bad = parseTextureFilter("bilinear");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::BadUsage);
  EXPECT_EQ(*parseRenderMode(renderModeName(RenderMode::TextureUnlit)), RenderMode::TextureUnlit);
}

// Goldens from a stored spot MCGIM (tests/golden/spot_mcgim.exr, spot.glb at 20K samples) so they check the texture
// transfer and the engine, not the builder.
using test::expectMatchesGolden;

// GIM's coarse geometry with a fine normal map: each coarse level of the stored horse chain, drawn with its own
// baked normal map, is closer to the source mesh drawn with its own normals (same camera) than the level shaded
// with its §3 normals alone; every map is a k× texture of its level's grid.
TEST_F(TextureRender, CoarseLevelsWithTheirNormalMapsShadeCloserToTheSource) {
  auto levels = readMcgimLevels(std::string(MCGIM_TEST_DATA_DIR) + "/../golden/horse_levels.exr");
  ASSERT_TRUE(levels.ok()) << levels.error().message;
  auto source = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  ASSERT_TRUE(source.ok());
  auto maps = bakeNormalMaps(*levels, *source, 2);
  ASSERT_TRUE(maps.ok()) << maps.error().message;
  ASSERT_EQ(maps->size(), levels->size());
  std::vector<std::vector<RgbaImage>> chains;
  for (size_t k = 0; k < maps->size(); ++k) {
    auto scale = textureScaleFor((*levels)[k], (*maps)[k], "map");
    ASSERT_TRUE(scale.ok()) << scale.error().message;
    EXPECT_EQ(*scale, normalMapScale(*levels, k, 2));
    EXPECT_GE(*scale, 2 << k) << "about level 0's texel density";
    chains.push_back(mcgimMipChain((*maps)[k]));
  }
  RenderOptions o;
  o.width = o.height = 256;
  auto reference = renderMesh(*engine_, *source, definedBounds((*levels)[0]), o);
  ASSERT_TRUE(reference) << reference.error().message;
  for (int level : {1, 2}) {
    o.level = level;
    o.mode = RenderMode::Shaded;
    o.level_textures = nullptr;
    auto plain = renderMcgimLevels(*engine_, *levels, o);
    ASSERT_TRUE(plain) << plain.error().message;
    o.mode = RenderMode::NormalMap;
    o.level_textures = &chains;
    auto mapped = renderMcgimLevels(*engine_, *levels, o);
    ASSERT_TRUE(mapped) << mapped.error().message;
    const double plain_psnr = coveredPsnr(*plain, *reference, kClearColor);
    const double mapped_psnr = coveredPsnr(*mapped, *reference, kClearColor);
    std::printf("horse level %d: image PSNR against the source %.2f dB shaded, %.2f dB normal-mapped\n", level,
                plain_psnr, mapped_psnr);
    EXPECT_GT(mapped_psnr, plain_psnr + 1.0) << "level " << level;
  }
}

TEST_F(TextureRender, StoredSpotTexturesMatchGoldens) {
  auto image = readMcgim(golden("spot_mcgim.exr"));
  ASSERT_TRUE(image) << image.error().message;
  auto mesh = loadMesh(asset("spot.glb"));
  ASSERT_TRUE(mesh);
  auto source_texture = loadSourceTexture(*mesh);
  ASSERT_TRUE(source_texture);
  RenderOptions o;
  o.width = 256;
  o.height = 192;
  o.camera.yaw_deg = 40;
  o.camera.pitch_deg = 15;
  for (TextureSignal signal : {TextureSignal::Source, TextureSignal::Checker, TextureSignal::Normals}) {
    TextureOptions to;
    to.signal = signal;
    auto texture = transferTexture(*image, *mesh, *source_texture, to);
    ASSERT_TRUE(texture) << texture.error().message;
    std::vector<RgbaImage> levels = mcgimMipChain(*texture);
    o.texture = &levels;
    o.mode = signal == TextureSignal::Source ? RenderMode::Texture : RenderMode::TextureUnlit;
    auto im = renderMcgim(*engine_, *image, o);
    ASSERT_TRUE(im) << im.error().message;
    expectMatchesGolden(*im, std::string("spot_texture_") + textureSignalName(signal));
  }
}

// ---------------------------------------------------------------------------------------------------------
// The viewer's texture mode (`mcgim view FILE --texture TEX.png`), scripted in a window: the X server in DISPLAY,
// else a private Xvfb (x_display.h).

class TextureViewer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("MCGIM_DEVICE", "llvmpipe", 1);
    test::XDisplay::start("1280x800x24");
  }
  static void TearDownTestSuite() {
    unsetenv("MCGIM_DEVICE");
    test::XDisplay::stop();
  }
  void SetUp() override {
    ASSERT_TRUE(test::XDisplay::available()) << "no X display: install xvfb (Xvfb) or set DISPLAY";
  }
};

TEST_F(TextureViewer, ShowsTheTextureModeWithoutValidationMessagesAndRefusesAForeignTexture) {
  const std::string exr = golden("spot_mcgim.exr");
  auto image = readMcgim(exr);
  ASSERT_TRUE(image) << image.error().message;
  TextureOptions to;
  to.signal = TextureSignal::Checker;
  auto texture = transferTexture(*image, {}, {}, to);
  ASSERT_TRUE(texture) << texture.error().message;
  const std::string png = std::string(MCGIM_TEST_OUTPUT_DIR) + "/viewer_spot_checker.png";
  ASSERT_TRUE(writePng(*texture, png));
  ViewerOptions o;
  o.file = exr;
  o.texture = png;
  o.width = 960;
  o.height = 540;
  o.frames = 3;
  o.validation = true;
  o.psnr_samples = 0;
  o.screenshot = std::string(MCGIM_TEST_OUTPUT_DIR) + "/viewer_spot_texture.png";
  auto report = runViewer(o);
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(report->frames, 3);
  EXPECT_TRUE(report->drew_texture);
  EXPECT_EQ(report->validation_messages, 0u);
  // A texture made for another MCGIM is refused (scripted runs fail on it).
  const std::string other = std::string(MCGIM_TEST_OUTPUT_DIR) + "/viewer_other.png";
  RgbaImage small = redIsland(33, 17);
  ASSERT_TRUE(writePng(small, other));
  o.texture = other;
  auto refused = runViewer(o);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::BadInput) << refused.error().message;
}

}  // namespace
}  // namespace mcgim
