// §4.3 chart packing after chartify (25 charts) and parametrize, which run once per mesh outside the timing.
// Issue 5 target: the horse at a budget of 65,536 samples in under 5 s on the 2-core machine, packing
// efficiency >= 75.6% (the paper's Table 1). Counters: efficiency, W, H, scale attempts.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "pack.h"
#include "sample.h"

namespace {

struct Prepared {
  mcgim::Mesh mesh;
  mcgim::Charts charts;
  mcgim::Atlas atlas;
};

const Prepared& prepared(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[name];
  if (!slot) {
    auto m = mcgim::loadMesh(std::string(MCGIM_SHARED_MESHES_DIR) + "/" + name);
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      std::exit(1);
    }
    slot = std::make_unique<Prepared>();
    slot->mesh = std::move(m).value();
    mcgim::Topology t = mcgim::buildTopology(slot->mesh);
    slot->charts = mcgim::chartify(slot->mesh, t, {});
    slot->atlas = mcgim::parametrize(slot->mesh, slot->charts, {});
  }
  return *slot;
}

void packMesh(benchmark::State& state, const std::string& name, bool holes = true) {
  const Prepared& p = prepared(name);
  mcgim::PackOptions o;
  o.budget = size_t(state.range(0));
  o.use_holes = holes;
  mcgim::Layout layout;
  for (auto _ : state) {
    auto l = mcgim::pack(p.mesh, p.charts, p.atlas, o);
    if (!l) {
      state.SkipWithError(l.error().message.c_str());
      return;
    }
    layout = std::move(*l);
  }
  state.counters["charts"] = double(p.charts.charts.size());
  state.counters["efficiency_pct"] = 100.0 * layout.packing_efficiency;
  state.counters["walk_efficiency_pct"] = 100.0 * layout.walk_packing_efficiency;
  state.counters["grown"] = double(layout.grown_charts);
  state.counters["packed_stretch_pct"] = 100.0 * layout.stretch_efficiency;
  state.counters["W"] = layout.width;
  state.counters["H"] = layout.height;
  state.counters["scales"] = layout.scale_attempts;
}

void BM_PackHorse(benchmark::State& state) { packMesh(state, "horse.ply"); }
BENCHMARK(BM_PackHorse)->Arg(65536)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
// The horizon-only Tetris (use_holes = false), the packer before the gaps under overhangs were used.
void BM_PackHorseSkyline(benchmark::State& state) { packMesh(state, "horse.ply", false); }
BENCHMARK(BM_PackHorseSkyline)->Arg(65536)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// One scale's rasterization (25 charts × 16 orientations, one thread), near the scale the horse fits at 64K:
// the floor under the walk's cost per scale. cached:1 as the walk does it (each chart's uv boundary edges
// computed once, chartBoundaryEdges), cached:0 with rasterizeChart finding them on every call.
void BM_RasterizeHorseOneScale(benchmark::State& state) {
  const Prepared& p = prepared("horse.ply");
  double uv_area = 0;
  for (const auto& c : p.atlas.charts) uv_area += c.uv_area;
  const double scale = 0.85 * std::sqrt(65536.0 / uv_area);
  const bool cached = state.range(0) != 0;
  std::vector<mcgim::UvEdges> edges;
  for (const auto& c : p.atlas.charts) edges.push_back(mcgim::chartBoundaryEdges(c));
  size_t defined = 0;
  for (auto _ : state) {
    defined = 0;
    for (size_t c = 0; c < p.charts.charts.size(); ++c)
      for (int k = 0; k < 16; ++k)
        defined +=
            (cached ? mcgim::rasterizeChart(p.mesh, p.charts.charts[c], p.atlas.charts[c], scale, k, 16, edges[c])
                    : mcgim::rasterizeChart(p.mesh, p.charts.charts[c], p.atlas.charts[c], scale, k, 16))
                .defined;
  }
  state.counters["defined"] = double(defined);
}
BENCHMARK(BM_RasterizeHorseOneScale)->ArgName("cached")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// Every asset at 16K, 64K and 256K samples, one run each.
void BM_PackAll(benchmark::State& state, const char* name) { packMesh(state, name); }
void BM_PackAllSkyline(benchmark::State& state, const char* name) { packMesh(state, name, false); }
#define MCGIM_PACK_ALL(name, file)                 \
  BENCHMARK_CAPTURE(BM_PackAll, name, file)        \
      ->Arg(16384)                                 \
      ->Arg(65536)                                 \
      ->Arg(262144)                                \
      ->Unit(benchmark::kMillisecond)              \
      ->UseRealTime()                              \
      ->Iterations(1);                             \
  BENCHMARK_CAPTURE(BM_PackAllSkyline, name, file) \
      ->Arg(16384)                                 \
      ->Arg(65536)                                 \
      ->Arg(262144)                                \
      ->Unit(benchmark::kMillisecond)              \
      ->UseRealTime()                              \
      ->Iterations(1)
MCGIM_PACK_ALL(horse, "horse.ply");
MCGIM_PACK_ALL(cow, "cow.ply");
MCGIM_PACK_ALL(bunny, "stanford-bunny.obj");
MCGIM_PACK_ALL(fandisk, "fandisk.obj");
MCGIM_PACK_ALL(rocker_arm, "rocker-arm.off");
MCGIM_PACK_ALL(spot, "spot.obj");
MCGIM_PACK_ALL(teapot, "teapot.obj");
MCGIM_PACK_ALL(woody, "woody.obj");

}  // namespace
