// §4.1 chartification time: the horse (97K faces) and the horse split 1-to-4 (388K faces), so the growth
// with face count shows. Counters: charts, rounds (bootstrap and after), how it stopped, time per round.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "chartify.h"
#include "procedural.h"

namespace mcgim {
namespace {

struct Loaded {
  Mesh mesh;
  Topology topology;
};

// The horse subdivided `levels` times, loaded once per level.
const Loaded* horse(int levels) {
  static std::map<int, std::unique_ptr<Loaded>> cache;
  auto it = cache.find(levels);
  if (it != cache.end()) return it->second.get();
  Result<Mesh> m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  if (!m.ok()) {
    std::fprintf(stderr, "%s\n", m.error().message.c_str());
    return nullptr;
  }
  auto loaded = std::make_unique<Loaded>();
  loaded->mesh = std::move(m.value());
  for (int i = 0; i < levels; ++i) loaded->mesh = subdivideMidpoint(loaded->mesh);
  loaded->topology = buildTopology(loaded->mesh);
  return (cache[levels] = std::move(loaded)).get();
}

void BM_ChartifyHorse(benchmark::State& state) {
  const Loaded* h = horse(static_cast<int>(state.range(0)));
  if (!h) {
    state.SkipWithError("horse.ply did not load");
    return;
  }
  ChartifyOptions o;
  o.charts = static_cast<int>(state.range(1));
  Charts charts;
  double seconds = 0;
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    charts = chartify(h->mesh, h->topology, o);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(charts.face_chart.data());
  }
  const ChartifyMetrics m = measureCharts(charts);
  state.counters["faces"] = static_cast<double>(h->mesh.faces.size());
  state.counters["charts"] = static_cast<double>(m.charts);
  state.counters["bootstrap_rounds"] = m.bootstrap_iterations;
  state.counters["rounds"] = m.iterations;
  state.counters["converged"] = m.converged;
  state.counters["cycled"] = m.cycled;
  state.counters["capped"] = m.capped;
  const double rounds = static_cast<double>(m.iterations + m.bootstrap_iterations);
  state.counters["ms_per_round"] = 1e3 * seconds / (rounds * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_ChartifyHorse)->Args({0, 25})->Args({0, 100})->Args({1, 25})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mcgim
