// §4.3 chart packing: the Tetris packer on hand-made and random footprints, the rectangle search, the scale
// walk, and the whole stage on the horse.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>

#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"
#include "sample.h"

using namespace mcgim;

namespace {

constexpr double kPi = 3.14159265358979323846;

Footprint rectFootprint(int w, int h) { return makeFootprint(w, h, std::vector<uint8_t>(size_t(w) * h, 1)); }

// A star-shaped polygon around the origin (radius per vertex), area ~ π·r².
struct Blob {
  std::vector<double> radius;
  double area() const {
    double a = 0;
    const size_t n = radius.size();
    for (size_t i = 0; i < n; ++i) a += 0.5 * radius[i] * radius[(i + 1) % n] * std::sin(2 * kPi / double(n));
    return a;
  }
};

Blob randomBlob(std::mt19937& rng, double size) {
  std::uniform_real_distribution<double> u(0.35, 1.0);
  Blob b;
  const int n = 5 + int(rng() % 8);
  for (int i = 0; i < n; ++i) b.radius.push_back(size * u(rng));
  return b;
}

// Samples whose centre lies inside the blob rotated by 2πk/K and scaled by `scale` (test-local rasterizer).
Footprint rasterizeBlob(const Blob& b, double scale, int k, int K) {
  const size_t n = b.radius.size();
  std::vector<Vec2> poly(n);
  const double rot = 2 * kPi * k / K;
  for (size_t i = 0; i < n; ++i) {
    const double t = 2 * kPi * double(i) / double(n) + rot;
    poly[i] = {std::cos(t) * b.radius[i] * scale, std::sin(t) * b.radius[i] * scale};
  }
  double r = 0;
  for (double v : b.radius) r = std::max(r, v * scale);
  const int half = int(std::ceil(r)) + 1, side = 2 * half + 1;
  std::vector<uint8_t> mask(size_t(side) * side, 0);
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const Vec2 p{double(i - half), double(j - half)};
      bool inside = false;
      for (size_t e = 0, f = n - 1; e < n; f = e++) {
        const Vec2 a = poly[e], c = poly[f];
        if ((a.y > p.y) != (c.y > p.y) && p.x < (c.x - a.x) * (p.y - a.y) / (c.y - a.y) + a.x) inside = !inside;
      }
      mask[size_t(j) * side + i] = inside;
    }
  // Never empty: a rasterizer always keeps a chart's seed sample.
  mask[size_t(half) * side + half] = 1;
  return makeFootprint(side, side, mask);
}

std::vector<Footprint> blobFootprints(const std::vector<Blob>& blobs, double scale, int K) {
  std::vector<Footprint> f;
  for (const Blob& b : blobs)
    for (int k = 0; k < K; ++k) f.push_back(rasterizeBlob(b, scale, k, K));
  return f;
}

// Every property the packer promises, checked on the image the placements produce. Empty when all hold.
std::string checkPacking(const std::vector<Footprint>& footprints, int K, int width, int height,
                         const std::vector<ChartPlacement>& placements, int gutter, size_t* defined = nullptr) {
  std::vector<uint32_t> owner(size_t(width) * height, kNoPackedChart);
  size_t count = 0;
  for (size_t c = 0; c < placements.size(); ++c) {
    const ChartPlacement& p = placements[c];
    if (p.orientation < 0 || p.orientation >= K) return "chart " + std::to_string(c) + ": bad orientation";
    const Footprint& f = footprints[c * K + size_t(p.orientation)];
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        if (!f.mask[size_t(y) * f.width + x]) continue;
        const int ix = p.x + f.x0 + x, iy = p.y + f.y0 + y;
        if (ix < 0 || iy < 0 || ix >= width || iy >= height) return "chart " + std::to_string(c) + " leaves the image";
        uint32_t& o = owner[size_t(iy) * width + ix];
        if (o != kNoPackedChart) return "charts " + std::to_string(o) + " and " + std::to_string(c) + " overlap";
        o = uint32_t(c);
        ++count;
      }
  }
  // Chebyshev distance > gutter between charts; for gutter 1 this is the 2×2-quad rule.
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const uint32_t a = owner[size_t(y) * width + x];
      if (a == kNoPackedChart) continue;
      for (int dy = -gutter; dy <= gutter; ++dy)
        for (int dx = -gutter; dx <= gutter; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= width || v >= height) continue;
          const uint32_t b = owner[size_t(v) * width + u];
          if (b != kNoPackedChart && b != a)
            return "charts " + std::to_string(a) + " and " + std::to_string(b) + " closer than the gutter";
        }
    }
  if (defined) *defined = count;
  return {};
}

// The §3 rule directly: no quad (x,y)..(x+1,y+1) holds defined samples of two charts.
bool quadsHoldOneChart(const std::vector<uint32_t>& map, int width, int height) {
  for (int y = 0; y + 1 < height; ++y)
    for (int x = 0; x + 1 < width; ++x) {
      uint32_t seen = kNoPackedChart;
      for (int i = 0; i < 4; ++i) {
        const uint32_t c = map[size_t(y + i / 2) * width + x + (i == 1 || i == 2)];
        if (c == kNoPackedChart) continue;
        if (seen != kNoPackedChart && seen != c) return false;
        seen = c;
      }
    }
  return true;
}

std::vector<Blob> blobSet(uint32_t seed, int count) {
  std::mt19937 rng(seed);
  std::vector<Blob> blobs;
  for (int i = 0; i < count; ++i) blobs.push_back(randomBlob(rng, 0.5 + double(rng() % 100) / 100.0));
  return blobs;
}

double totalArea(const std::vector<Blob>& blobs) {
  double a = 0;
  for (const Blob& b : blobs) a += b.area();
  return a;
}

}  // namespace

TEST(Pack, FootprintIsTightBoxOfDefinedSamples) {
  std::vector<uint8_t> m(5 * 4, 0);
  m[1 * 5 + 2] = m[2 * 5 + 3] = 1;
  Footprint f = makeFootprint(5, 4, m);
  EXPECT_EQ(f.width, 2);
  EXPECT_EQ(f.height, 2);
  EXPECT_EQ(f.x0, 2);
  EXPECT_EQ(f.y0, 1);
  EXPECT_EQ(f.defined, 2u);
  EXPECT_EQ(f.mask, (std::vector<uint8_t>{1, 0, 0, 1}));
  EXPECT_EQ(makeFootprint(3, 3, std::vector<uint8_t>(9, 0)).defined, 0u);
}

TEST(Pack, GutterKeepsOneUndefinedColumnBetweenCharts) {
  std::vector<Footprint> two{rectFootprint(3, 3), rectFootprint(3, 3)};
  // Side by side the squares need 3 + 1 + 3 columns; stacked they need 7 rows.
  EXPECT_FALSE(packTetris(two, 1, 6, 3, 1));
  auto p = packTetris(two, 1, 7, 3, 1);
  ASSERT_TRUE(p);
  EXPECT_EQ(checkPacking(two, 1, 7, 3, p->placements, 1), "");
  EXPECT_EQ(std::abs(p->placements[0].x - p->placements[1].x), 4);
  EXPECT_TRUE(packTetris(two, 1, 3, 7, 1));
  EXPECT_FALSE(packTetris(two, 1, 3, 6, 1));
  // Without a gutter they touch.
  EXPECT_TRUE(packTetris(two, 1, 6, 3, 0));
}

TEST(Pack, TetrisFillsTheHorizonBeforeGoingUp) {
  // Four 2×2 squares in a 5×5 box with gutter 1 fill it exactly: two on the floor, two on top.
  std::vector<Footprint> four(4, rectFootprint(2, 2));
  auto p = packTetris(four, 1, 5, 5, 1);
  ASSERT_TRUE(p);
  EXPECT_EQ(checkPacking(four, 1, 5, 5, p->placements, 1), "");
  int bottom = 0;
  for (const auto& pl : p->placements) bottom += pl.y == 0;
  EXPECT_EQ(bottom, 2);
  EXPECT_FALSE(packTetris(std::vector<Footprint>(5, rectFootprint(2, 2)), 1, 5, 5, 1));
}

TEST(Pack, OrientationThatAvoidsWasteIsChosen) {
  // An L whose foot points down wastes the space under its arm; the packer must turn it so the bar lies flat.
  // Orientation 0: vertical bar 1×4 plus foot; orientation 1: a flat 4×1 bar (the L rotated, foot up).
  std::vector<uint8_t> tall(2 * 4, 0), flat(4 * 2, 0);
  for (int y = 0; y < 4; ++y) tall[size_t(y) * 2 + 0] = 1;
  tall[3 * 2 + 1] = 1;  // foot at the top right: a hole under it
  for (int x = 0; x < 4; ++x) flat[x] = 1;
  flat[4 + 3] = 1;  // foot above the bar's end: nothing under it
  std::vector<Footprint> f{makeFootprint(2, 4, tall), makeFootprint(4, 2, flat)};
  auto p = packTetris(f, 2, 8, 8, 1);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->placements[0].orientation, 1);
}

TEST(Pack, RandomChartsNeverOverlapAndKeepTheGutter) {
  const int K = 16;
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    auto blobs = blobSet(seed, 12);
    auto f = blobFootprints(blobs, 6.0, K);
    for (int gutter : {1, 2}) {
      PackOptions o;
      o.budget = 9000;
      o.gutter = gutter;
      auto p = packBestRectangle(f, o);
      ASSERT_TRUE(p) << "seed " << seed;
      EXPECT_LE(size_t(p->width) * p->height, o.budget);
      EXPECT_LT(double(std::max(p->width, p->height)) / std::min(p->width, p->height), o.max_aspect);
      size_t defined = 0;
      EXPECT_EQ(checkPacking(f, K, p->width, p->height, p->placements, gutter, &defined), "") << "seed " << seed;
      EXPECT_EQ(defined, p->defined);
      std::vector<Footprint> placed;
      for (size_t c = 0; c < blobs.size(); ++c) placed.push_back(f[c * K + size_t(p->placements[c].orientation)]);
      Layout l;
      l.width = p->width;
      l.height = p->height;
      l.placements = p->placements;
      EXPECT_TRUE(quadsHoldOneChart(layoutChartMap(l, placed), l.width, l.height));
    }
  }
}

TEST(Pack, EveryOrientationIsUsedOverATestSet) {
  const int K = 16;
  std::set<int> used;
  for (uint32_t seed = 1; seed <= 12 && used.size() < size_t(K); ++seed) {
    auto f = blobFootprints(blobSet(seed, 16), 5.0, K);
    PackOptions o;
    o.budget = 12000;
    auto p = packBestRectangle(f, o);
    ASSERT_TRUE(p);
    for (const auto& pl : p->placements) used.insert(pl.orientation);
  }
  EXPECT_EQ(used.size(), size_t(K));
}

TEST(Pack, RectangleSearchRespectsBudgetAndAspect) {
  const int K = 8;
  // Thin charts tempt the packer into a long strip; the aspect limit must hold anyway.
  std::vector<Footprint> f;
  for (int c = 0; c < 6; ++c)
    for (int k = 0; k < K; ++k) f.push_back(k % 2 ? rectFootprint(2, 30) : rectFootprint(30, 2));
  for (double aspect : {4.0, 2.0, 1.5}) {
    PackOptions o;
    o.orientations = K;
    o.budget = 4000;
    o.max_aspect = aspect;
    auto p = packBestRectangle(f, o);
    ASSERT_TRUE(p) << aspect;
    EXPECT_LE(size_t(p->width) * p->height, o.budget);
    EXPECT_LT(double(std::max(p->width, p->height)) / std::min(p->width, p->height), aspect);
    EXPECT_EQ(checkPacking(f, K, p->width, p->height, p->placements, 1), "");
  }
  PackOptions tight;
  tight.orientations = K;
  tight.budget = 300;  // less than the charts' defined samples
  EXPECT_FALSE(packBestRectangle(f, tight));
}

// The refined sweep skips the runs at the tallest heights that the first sweep saw stop for good (no small
// chart left unplaced, under no area cap): they would stop the same way with placements anywhere.
TEST(Pack, RefinedSweepSkipsOnlyRunsThatWouldStopTheSameWay) {
  const int K = 16;
  size_t skipped = 0;
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    for (double scale : {5.0, 5.6}) {
      const auto f = blobFootprints(blobSet(seed, 14), scale, K);
      PackOptions o;
      o.budget = 9000;
      const detail::ShapeSet set = detail::prepareShapes(f, K, o.gutter);
      std::vector<uint8_t> settled;
      if (!detail::sweepRectangles(set, o, false, &settled)) continue;
      skipped += size_t(std::count(settled.begin(), settled.end(), uint8_t{1}));
      const auto with = detail::sweepRectangles(set, o, true, &settled);
      const auto without = detail::sweepRectangles(set, o, true);
      ASSERT_TRUE(with && without) << seed;
      EXPECT_EQ(with->width, without->width) << seed;
      EXPECT_EQ(with->height, without->height) << seed;
      ASSERT_EQ(with->placements.size(), without->placements.size());
      for (size_t c = 0; c < with->placements.size(); ++c) {
        EXPECT_EQ(with->placements[c].orientation, without->placements[c].orientation) << seed << " chart " << c;
        EXPECT_EQ(with->placements[c].x, without->placements[c].x) << seed << " chart " << c;
        EXPECT_EQ(with->placements[c].y, without->placements[c].y) << seed << " chart " << c;
      }
    }
  }
  EXPECT_GT(skipped, 0u);
}

// The same rectangle, scale and placement of every chart.
void expectSameLayout(const Layout& a, const Layout& b, const std::string& label) {
  EXPECT_EQ(a.width, b.width) << label;
  EXPECT_EQ(a.height, b.height) << label;
  EXPECT_EQ(a.scale, b.scale) << label;
  ASSERT_EQ(a.placements.size(), b.placements.size()) << label;
  for (size_t i = 0; i < a.placements.size(); ++i) {
    EXPECT_EQ(a.placements[i].orientation, b.placements[i].orientation) << label;
    EXPECT_EQ(a.placements[i].x, b.placements[i].x) << label;
    EXPECT_EQ(a.placements[i].y, b.placements[i].y) << label;
  }
}

// Twenty blobs (seed 7), 16 orientations, packed under a budget of 8,000.
struct BlobPacking {
  std::vector<Blob> blobs = blobSet(7, 20);
  FootprintFn fn = [this](size_t c, double s, int k) { return rasterizeBlob(blobs[c], s, k, 16); };
  Result<Layout> pack(PackOptions o) const {
    o.budget = 8000;
    return packFootprints(blobs.size(), totalArea(blobs), fn, o);
  }
};

TEST(Pack, IsDeterministicAndIndependentOfThreads) {
  const BlobPacking p;
  PackOptions o;
  auto a = p.pack(o);
  auto b = p.pack(o);
  auto c = [&] {
    ThreadLimit one(1);
    return p.pack(o);
  }();
  ASSERT_TRUE(a && b && c);
  expectSameLayout(*a, *b, "run twice");
  expectSameLayout(*a, *c, "one thread");
}

// A hint (the scale a remedy's previous attempt packed at) gives the walk's packing from the top in fewer
// attempts, whether the hint is a little below the scale that fits, at it, or above it.
TEST(Pack, AHintedWalkFindsTheSamePackingInFewerAttempts) {
  const BlobPacking p;
  const PackOptions o;
  auto plain = p.pack(o);
  ASSERT_TRUE(plain);
  ASSERT_GT(plain->scale_attempts, 4);
  for (double f : {0.95, 1.0, 1.02}) {
    PackOptions h = o;
    h.start_scale_hint = plain->scale * f;
    auto l = p.pack(h);
    ASSERT_TRUE(l) << f;
    expectSameLayout(*l, *plain, "hint x" + std::to_string(f));
    EXPECT_LT(l->scale_attempts, plain->scale_attempts) << f;
    std::printf("hint x%.2f: %d attempts (no hint: %d)\n", f, l->scale_attempts, plain->scale_attempts);
  }
}

// Coarse to fine: the walks at a quarter of the budget and below predict where the walk at the budget starts;
// it finds the direct walk's packing in a few attempts at the budget.
TEST(Pack, CoarseToFineFindsTheDirectWalksPackingInFewAttemptsAtTheBudget) {
  const std::vector<Blob> blobs = blobSet(7, 20);
  FootprintFn fn = [&](size_t c, double s, int k) { return rasterizeBlob(blobs[c], s, k, 16); };
  for (size_t budget : {size_t(16384), size_t(65536), size_t(131072)}) {
    PackOptions direct;
    direct.budget = budget;
    direct.coarse_to_fine = false;
    PackOptions c2f = direct;
    c2f.coarse_to_fine = true;
    auto a = packFootprints(blobs.size(), totalArea(blobs), fn, direct);
    auto b = packFootprints(blobs.size(), totalArea(blobs), fn, c2f);
    ASSERT_TRUE(a && b) << budget;
    expectSameLayout(*b, *a, "budget " + std::to_string(budget));
    EXPECT_EQ(a->coarse_attempts, 0);
    EXPECT_GT(b->coarse_attempts, 0);
    EXPECT_LE(b->scale_attempts, 4) << budget;
    EXPECT_GT(a->scale_attempts, 2 * b->scale_attempts) << budget;
    std::printf("budget %zu: direct %d attempts; coarse to fine %d (+%d at coarser budgets)\n", budget,
                a->scale_attempts, b->scale_attempts, b->coarse_attempts);
  }
}

TEST(Pack, ScaleWalkStopsAtTheFirstScaleThatFits) {
  auto blobs = blobSet(3, 15);
  const int K = 16;
  FootprintFn fn = [&](size_t c, double s, int k) { return rasterizeBlob(blobs[c], s, k, K); };
  PackOptions o;
  o.budget = 6000;
  auto l = packFootprints(blobs.size(), totalArea(blobs), fn, o);
  ASSERT_TRUE(l) << l.error().message;
  EXPECT_GT(l->scale_attempts, 1);
  EXPECT_NEAR(l->scale, l->start_scale * std::pow(1 - o.scale_step, l->scale_index), 1e-9 * l->scale);
  // The walk started at 100% efficiency: the scale before its first holds more samples than the budget.
  const int first = l->scale_index - (l->scale_attempts - 1);
  if (first > 0) {
    size_t d0 = 0;
    for (size_t c = 0; c < blobs.size(); ++c)
      d0 += rasterizeBlob(blobs[c], l->start_scale * std::pow(1 - o.scale_step, first - 1), 0, K).defined;
    EXPECT_GT(d0, o.budget);
  }
  // The packing is what the walk claims, with the scale's own footprints.
  auto f = blobFootprints(blobs, l->scale, K);
  size_t defined = 0;
  EXPECT_EQ(checkPacking(f, K, l->width, l->height, l->placements, o.gutter, &defined), "");
  EXPECT_EQ(defined, l->defined_samples);
  EXPECT_DOUBLE_EQ(l->packing_efficiency, double(defined) / (double(l->width) * l->height));
  EXPECT_LE(size_t(l->width) * l->height, o.budget);
  // The scale one step larger does not fit anywhere under the budget.
  auto bigger = blobFootprints(blobs, l->scale / (1 - o.scale_step), K);
  EXPECT_FALSE(packBestRectangle(bigger, o));
}

TEST(Pack, TooSmallBudgetNamesABudgetThatFits) {
  // 40 charts cannot shrink below a few samples each plus their gutter.
  auto blobs = blobSet(5, 40);
  const int K = 4;
  FootprintFn fn = [&](size_t c, double s, int k) { return rasterizeBlob(blobs[c], s, k, K); };
  PackOptions o;
  o.orientations = K;
  o.budget = 60;
  auto l = packFootprints(blobs.size(), totalArea(blobs), fn, o);
  ASSERT_FALSE(l);
  EXPECT_EQ(l.error().code, ErrorCode::Budget);
  const std::string& m = l.error().message;
  const auto at = m.find("smallest budget that fits is ");
  ASSERT_NE(at, std::string::npos) << m;
  o.budget = std::stoull(m.substr(at + 29));
  EXPECT_GT(o.budget, 60u);
  EXPECT_TRUE(packFootprints(blobs.size(), totalArea(blobs), fn, o));
  // Fewer samples than charts: the walk still ends.
  o.budget = 20;
  auto tiny = packFootprints(blobs.size(), totalArea(blobs), fn, o);
  ASSERT_FALSE(tiny);
  EXPECT_EQ(tiny.error().code, ErrorCode::Budget);
}

TEST(Pack, RejectsBadInput) {
  FootprintFn fn = [](size_t, double, int) { return rectFootprint(1, 1); };
  auto none = packFootprints(0, 1.0, fn);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::BadInput);
  auto flat = packFootprints(3, 0.0, fn);
  ASSERT_FALSE(flat);
  EXPECT_EQ(flat.error().code, ErrorCode::BadInput);
  PackOptions o;
  o.max_aspect = 1.0;
  auto bad = packFootprints(3, 1.0, fn, o);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::BadUsage);
  Mesh mesh;
  Charts charts;
  charts.charts.resize(2);
  Atlas atlas;
  atlas.charts.resize(1);
  auto mismatch = pack(mesh, charts, atlas);
  ASSERT_FALSE(mismatch);
  EXPECT_EQ(mismatch.error().code, ErrorCode::BadInput);
}

// The whole stage on spot (chartify → parametrize → pack; the horse is in bench_pack): the charts rasterized again at
// the layout's scale and orientations are exactly what was packed, inside the budget and aspect limit, with the gutter.
// spot.obj chartified (25 charts) and parametrized, shared by the pack() tests on it.
struct SpotAtlas {
  Mesh mesh;
  Charts charts;
  Atlas atlas;
};
const SpotAtlas& spotAtlas() {
  static const SpotAtlas s = [] {
    SpotAtlas r;
    auto loaded = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/spot.obj");
    EXPECT_TRUE(loaded) << loaded.error().message;
    if (loaded) r.mesh = std::move(*loaded);
    r.charts = chartify(r.mesh, buildTopology(r.mesh), {});
    r.atlas = parametrize(r.mesh, r.charts, {});
    return r;
  }();
  return s;
}

// The charts rasterized again at their placed scale and orientation (`placed`, layoutFootprints) lie in the
// layout without overlap and with the gutter, and hold its defined samples. Returns their count.
size_t expectPackedAsRasterized(const std::vector<Footprint>& placed, const Layout& l, int gutter) {
  std::vector<ChartPlacement> as_single = l.placements;
  for (auto& p : as_single) p.orientation = 0;
  size_t defined = 0;
  EXPECT_EQ(checkPacking(placed, 1, l.width, l.height, as_single, gutter, &defined), "");
  EXPECT_EQ(defined, l.defined_samples);
  return defined;
}

TEST(Pack, SpotLayoutHoldsItsRasterizedCharts) {
  const auto& [mesh, charts, atlas] = spotAtlas();
  PackOptions o;
  o.budget = 16384;
  o.grow_charts = false;  // the walk's layout; ChartGrowth* below check the grown one
  auto layout = pack(mesh, charts, atlas, o);
  ASSERT_TRUE(layout) << layout.error().message;
  const Layout& l = *layout;
  EXPECT_LE(size_t(l.width) * l.height, o.budget);
  EXPECT_LT(double(std::max(l.width, l.height)) / std::min(l.width, l.height), o.max_aspect);
  ASSERT_EQ(l.placements.size(), charts.charts.size());
  std::vector<Footprint> placed = layoutFootprints(mesh, charts, atlas, l);
  const size_t defined = expectPackedAsRasterized(placed, l, o.gutter);
  EXPECT_DOUBLE_EQ(l.packing_efficiency, double(defined) / (double(l.width) * l.height));
  std::vector<uint32_t> map = layoutChartMap(l, placed);
  EXPECT_TRUE(quadsHoldOneChart(map, l.width, l.height));
  EXPECT_EQ(size_t(std::count_if(map.begin(), map.end(), [](uint32_t c) { return c != kNoPackedChart; })), defined);
  for (size_t c = 0; c < placed.size(); ++c) {
    EXPECT_EQ(l.placements[c].scale, l.scale);
    EXPECT_GT(placed[c].defined, 0u) << "chart " << c;
  }
}

// PackOptions::chart_scale: a chart packed at twice the common scale holds about four times the samples it
// would at the common scale, and every chart's raster at its placed scale is what was packed.
TEST(Pack, ChartScaleMultipliesOneChartsScale) {
  const auto& [mesh, charts, atlas] = spotAtlas();
  PackOptions o;
  o.budget = 16384;
  o.grow_charts = false;
  o.chart_scale.assign(charts.charts.size(), 1.0);
  const size_t big = 0;
  o.chart_scale[big] = 2.0;
  auto layout = pack(mesh, charts, atlas, o);
  ASSERT_TRUE(layout) << layout.error().message;
  const Layout& l = *layout;
  EXPECT_LE(size_t(l.width) * l.height, o.budget);
  for (size_t c = 0; c < l.placements.size(); ++c)
    EXPECT_DOUBLE_EQ(l.placements[c].scale, l.scale * o.chart_scale[c]) << "chart " << c;
  std::vector<Footprint> placed = layoutFootprints(mesh, charts, atlas, l);
  expectPackedAsRasterized(placed, l, o.gutter);
  Layout common = l;
  for (auto& p : common.placements) p.scale = l.scale;
  std::vector<Footprint> at_common = layoutFootprints(mesh, charts, atlas, common);
  const double ratio = double(placed[big].defined) / double(at_common[big].defined);
  EXPECT_GT(ratio, 3.5);
  EXPECT_LT(ratio, 4.5);
  for (size_t c = 1; c < placed.size(); ++c) EXPECT_EQ(placed[c].defined, at_common[c].defined) << "chart " << c;

  PackOptions wrong_size = o;
  wrong_size.chart_scale.pop_back();
  auto refused = pack(mesh, charts, atlas, wrong_size);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::BadUsage);
  PackOptions zero = o;
  zero.chart_scale[1] = 0;
  refused = pack(mesh, charts, atlas, zero);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, ErrorCode::BadUsage);
}

// PackOptions::grow_charts on spot at 16K and 64K: the same rectangle and orientations as the walk's layout,
// every chart at least its walk scale, the grown charts rasterized at their placed scale lie in the layout
// without overlap and with the gutter (no quad holds two charts), more defined samples than the walk's, and the
// stretch efficiency as packed within grow_stretch_loss of the walk's.
TEST(Pack, ChartGrowthAddsSamplesInsideTheSameRectangleWithTheGutter) {
  const auto& [mesh, charts, atlas] = spotAtlas();
  for (size_t budget : {size_t(16384), size_t(65536)}) {
    PackOptions walk_only;
    walk_only.budget = budget;
    walk_only.grow_charts = false;
    PackOptions o = walk_only;
    o.grow_charts = true;
    auto w = pack(mesh, charts, atlas, walk_only);
    auto g = pack(mesh, charts, atlas, o);
    ASSERT_TRUE(w && g);
    EXPECT_EQ(g->width, w->width);
    EXPECT_EQ(g->height, w->height);
    EXPECT_EQ(g->scale, w->scale);
    EXPECT_EQ(g->walk_defined_samples, w->defined_samples);
    EXPECT_DOUBLE_EQ(g->walk_packing_efficiency, w->packing_efficiency);
    EXPECT_GT(g->defined_samples, w->defined_samples) << budget;
    EXPECT_GT(g->grown_charts, 0u);
    size_t larger = 0;
    for (size_t c = 0; c < g->placements.size(); ++c) {
      EXPECT_EQ(g->placements[c].orientation, w->placements[c].orientation);
      EXPECT_GE(g->placements[c].scale, w->placements[c].scale);
      larger += g->placements[c].scale > w->placements[c].scale;
    }
    EXPECT_EQ(larger, g->grown_charts);
    std::vector<Footprint> placed = layoutFootprints(mesh, charts, atlas, *g);
    const size_t defined = expectPackedAsRasterized(placed, *g, o.gutter);
    EXPECT_DOUBLE_EQ(g->packing_efficiency, double(defined) / (double(g->width) * g->height));
    EXPECT_TRUE(quadsHoldOneChart(layoutChartMap(*g, placed), g->width, g->height));
    EXPECT_NEAR(w->stretch_efficiency, atlas.stretch_efficiency, 1e-12);
    EXPECT_LT(g->stretch_efficiency, w->stretch_efficiency);
    EXPECT_GE(g->stretch_efficiency, w->stretch_efficiency - o.grow_stretch_loss);
    std::printf(
        "spot %zu: %dx%d, %zu -> %zu defined (%.2f%% -> %.2f%%), %zu charts grown in %d steps, stretch %.3f%% -> "
        "%.3f%%\n",
        budget, g->width, g->height, w->defined_samples, g->defined_samples, 100 * w->packing_efficiency,
        100 * g->packing_efficiency, g->grown_charts, g->grow_steps, 100 * w->stretch_efficiency,
        100 * g->stretch_efficiency);
    auto again = pack(mesh, charts, atlas, o);
    ASSERT_TRUE(again);
    for (size_t c = 0; c < g->placements.size(); ++c) {
      EXPECT_EQ(again->placements[c].x, g->placements[c].x);
      EXPECT_EQ(again->placements[c].y, g->placements[c].y);
      EXPECT_EQ(again->placements[c].scale, g->placements[c].scale);
    }
  }
}

// The packing target: the horse, 25 charts, 65,536 samples packs at least as efficiently as the paper's Table 1
// (75.6%), inside the budget and aspect limit, with the stretch efficiency as packed at least the paper's 99.2%.
TEST(Pack, HorseAt64KPacksAtLeastAsEfficientlyAsThePaper) {
  auto loaded = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  ASSERT_TRUE(loaded) << loaded.error().message;
  const Mesh& mesh = *loaded;
  const Charts charts = chartify(mesh, buildTopology(mesh), {});
  ASSERT_EQ(charts.charts.size(), 25u);
  const Atlas atlas = parametrize(mesh, charts, {});
  PackOptions o;
  o.budget = 65536;
  auto l = pack(mesh, charts, atlas, o);
  ASSERT_TRUE(l) << l.error().message;
  std::printf("horse 64K: %dx%d, %zu defined, %.2f%% (%.2f%% before growth), stretch %.3f%% as packed\n", l->width,
              l->height, l->defined_samples, 100 * l->packing_efficiency, 100 * l->walk_packing_efficiency,
              100 * l->stretch_efficiency);
  EXPECT_LE(size_t(l->width) * l->height, o.budget);
  EXPECT_LT(double(std::max(l->width, l->height)) / std::min(l->width, l->height), o.max_aspect);
  EXPECT_GE(l->packing_efficiency, 0.756);
  EXPECT_GE(l->stretch_efficiency, 0.992);
  std::vector<Footprint> placed = layoutFootprints(mesh, charts, atlas, *l);
  expectPackedAsRasterized(placed, *l, o.gutter);
  EXPECT_TRUE(quadsHoldOneChart(layoutChartMap(*l, placed), l->width, l->height));
}

// stretchEfficiency is the L2 stretch efficiency of the definitions: all multipliers 1 give measureAtlas's efficiency;
// a common multiplier changes nothing; scaling one chart changes it exactly as measuring the scaled atlas does.
TEST(Pack, StretchEfficiencyOfScaledChartsMatchesMeasuringTheScaledAtlas) {
  const auto& [mesh, charts, atlas] = spotAtlas();
  const std::vector<ChartStretch> s = chartStretch(atlas);
  std::vector<double> m(s.size(), 1.0);
  EXPECT_NEAR(stretchEfficiency(s, m), measureAtlas(mesh, atlas).efficiency, 1e-9);
  std::vector<double> common(s.size(), 1.7);
  EXPECT_NEAR(stretchEfficiency(s, common), stretchEfficiency(s, m), 1e-12);
  m[3] = 1.2;
  m[7] = 0.9;
  Atlas scaled = atlas;
  for (size_t c = 0; c < scaled.charts.size(); ++c) {
    for (Vec2& u : scaled.charts[c].uv) u = u * m[c];
    scaled.charts[c].uv_area *= m[c] * m[c];
  }
  EXPECT_NEAR(stretchEfficiency(s, m), measureAtlas(mesh, scaled).efficiency, 1e-9);
  EXPECT_LT(stretchEfficiency(s, m), stretchEfficiency(s, common));
}

TEST(Pack, ChartsWithoutSamplesInSomeOrientationsArePackedInTheOthers) {
  // Chart 1 is empty in orientation 0, chart 2 in every orientation.
  std::vector<Footprint> f{rectFootprint(3, 2), rectFootprint(2, 3), Footprint{},
                           rectFootprint(4, 1), Footprint{},         Footprint{}};
  auto p = packTetris(f, 2, 8, 4, 1);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->placements[1].orientation, 1);
  EXPECT_EQ(p->defined, 6u + 4u);
  EXPECT_EQ(checkPacking(f, 2, 8, 4, p->placements, 1), "");
}

// Two one-legged 9×12 tables side by side (3-column legs outside, tops in rows 9-11) leave a gap 13 columns wide
// under their tops, split by the gutter column between them; an 11×1 bar fits there but in neither table's own gap
// nor on the horizon within 12 rows. The refined sweep's small-chart placement anywhere (the bar is at most half
// the mean chart size) puts it under both tops, so the tables' own 19×12 rectangle holds all three.
TEST(Pack, SmallChartGoesUnderTwoOverhangsAtOnceInTheRefinedSweep) {
  auto table = [](bool leg_left) {
    std::vector<uint8_t> m(9 * 12, 0);
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 9; ++x) m[size_t(y) * 9 + x] = y >= 9 || (leg_left ? x < 3 : x >= 6);
    return makeFootprint(9, 12, m);
  };
  std::vector<Footprint> f{table(true), table(false), rectFootprint(11, 1)};
  PackOptions o;
  o.orientations = 1;
  o.budget = 19 * 14;
  o.refine_heights = false;
  auto plain = packBestRectangle(f, o);
  ASSERT_TRUE(plain);
  EXPECT_GT(size_t(plain->width) * plain->height, size_t(19 * 12)) << "the bar has no place under the tops";
  o.refine_heights = true;
  auto p = packBestRectangle(f, o);
  ASSERT_TRUE(p);
  EXPECT_EQ(checkPacking(f, 1, p->width, p->height, p->placements, 1), "");
  EXPECT_EQ(p->width, 19);
  EXPECT_EQ(p->height, 12);
  EXPECT_LE(p->placements[2].y + 1, 8) << "under the tops, with the gutter";
}

TEST(Pack, ChartDropsIntoTheGapUnderAnOverhang) {
  // A 9×8 table (legs in columns 0 and 8, a 2-row top) leaves a 7×6 gap under its top; a 3×3 square fits
  // there with its gutter but not above the table, which fills the 9×8 rectangle.
  std::vector<uint8_t> table(9 * 8, 0);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 9; ++x) table[size_t(y) * 9 + x] = y >= 6 || x == 0 || x == 8;
  std::vector<Footprint> f{makeFootprint(9, 8, table), rectFootprint(3, 3)};
  auto p = packTetris(f, 1, 9, 8, 1);
  ASSERT_TRUE(p);
  EXPECT_EQ(checkPacking(f, 1, 9, 8, p->placements, 1), "");
  EXPECT_EQ(p->defined, f[0].defined + f[1].defined);
  EXPECT_LT(p->placements[1].y + 3, 8);
  // The horizon alone has no room for it; a rectangle search without holes needs a larger rectangle.
  PackOptions o;
  o.orientations = 1;
  o.budget = 9 * 8;
  o.use_holes = false;
  EXPECT_FALSE(packBestRectangle(f, o));
  o.use_holes = true;
  auto q = packBestRectangle(f, o);
  ASSERT_TRUE(q);
  EXPECT_EQ(checkPacking(f, 1, q->width, q->height, q->placements, 1), "");
}
