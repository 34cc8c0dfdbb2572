// §4.2 parametrization on the assets, the horse at 25 charts first.
// Counters: L2 stretch efficiency, flipped triangles, boundary overlaps, repairs, mean Newton steps.
#include <benchmark/benchmark.h>

#include <string>

#include "parametrize.h"

namespace mcgim {
namespace {

void runParametrize(benchmark::State& state, const std::string& file, int charts) {
  Result<Mesh> mesh = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + file);
  if (!mesh) {
    state.SkipWithError(mesh.error().message.c_str());
    return;
  }
  Topology topology = buildTopology(*mesh);
  ChartifyOptions co;
  co.charts = charts;
  Charts c = chartify(*mesh, topology, co);
  Atlas atlas;
  for (auto _ : state) {
    atlas = parametrize(*mesh, c);
    benchmark::DoNotOptimize(atlas.stretch_efficiency);
  }
  double steps = 0;
  for (const ChartParam& cp : atlas.charts) steps += cp.iterations;
  state.counters["charts"] = double(atlas.charts.size());
  state.counters["efficiency"] = atlas.stretch_efficiency;
  state.counters["flipped"] = double(atlas.flipped_triangles);
  state.counters["overlaps"] = double(atlas.boundary_overlaps);
  state.counters["repairs"] = double(atlas.repairs);
  state.counters["newton_steps"] = steps / double(std::max<size_t>(1, atlas.charts.size()));
}

void BM_ParametrizeHorse25(benchmark::State& s) { runParametrize(s, "horse.ply", 25); }
BENCHMARK(BM_ParametrizeHorse25)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_ParametrizeAsset25(benchmark::State& s) {
  static const char* kFiles[] = {"cow.ply",    "fandisk.obj", "rocker-arm.off", "spot.obj", "stanford-bunny.obj",
                                 "teapot.obj", "woody.obj"};
  runParametrize(s, kFiles[s.range(0)], 25);
  s.SetLabel(kFiles[s.range(0)]);
}
BENCHMARK(BM_ParametrizeAsset25)->DenseRange(0, 6)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace mcgim
