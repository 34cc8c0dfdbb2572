// Mesh input figures: parse alone (detail::read*), full load with clean-up, and the statistics/topology
// passes, on the assets. Timings on the 2-core development machine are pessimistic while others build.
#include <benchmark/benchmark.h>

#include "mesh.h"
#include "procedural.h"

using namespace mcgim;

namespace {

std::string asset(const char* name) { return std::string(MCGIM_ASSETS_DIR) + "/" + name; }

void loadAsset(benchmark::State& state, const char* name) {
  const std::string path = asset(name);
  size_t faces = 0;
  for (auto _ : state) {
    auto m = loadMesh(path);
    if (!m) {
      state.SkipWithError(m.error().message.c_str());
      return;
    }
    faces = m->faces.size();
    benchmark::DoNotOptimize(m->positions.data());
  }
  state.counters["faces"] = double(faces);
  state.counters["faces/s"] =
      benchmark::Counter(double(faces) * double(state.iterations()), benchmark::Counter::kIsRate);
}

void parseHorse(benchmark::State& state) {
  const std::string path = asset("horse.ply");
  for (auto _ : state) {
    LoadReport r;
    auto m = detail::readPly(path, r);
    benchmark::DoNotOptimize(m);
  }
}

Mesh horse() {
  auto m = loadMesh(asset("horse.ply"));
  return m ? std::move(m.value()) : makeIcosphere(6);
}

void cleanHorse(benchmark::State& state) {
  LoadReport r;
  auto raw = detail::readPly(asset("horse.ply"), r);
  if (!raw) {
    state.SkipWithError(raw.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    Mesh m = cleanMesh(raw.value());
    benchmark::DoNotOptimize(m.faces.data());
  }
}

void measureHorse(benchmark::State& state) {
  Mesh m = horse();
  for (auto _ : state) benchmark::DoNotOptimize(measureMesh(m));
}

void topologyHorse(benchmark::State& state) {
  Mesh m = horse();
  for (auto _ : state) benchmark::DoNotOptimize(buildTopology(m));
}

void icosphere(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(makeIcosphere(int(state.range(0))));
}

}  // namespace

BENCHMARK_CAPTURE(loadAsset, horse_ply, "horse.ply")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(loadAsset, bunny_obj, "stanford-bunny.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(loadAsset, rocker_arm_off, "rocker-arm.off")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(loadAsset, fandisk_gltf, "fandisk.gltf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(loadAsset, spot_glb, "spot.glb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(loadAsset, teapot_obj, "teapot.obj")->Unit(benchmark::kMillisecond);
BENCHMARK(parseHorse)->Unit(benchmark::kMillisecond);
BENCHMARK(cleanHorse)->Unit(benchmark::kMillisecond);
BENCHMARK(measureHorse)->Unit(benchmark::kMillisecond);
BENCHMARK(topologyHorse)->Unit(benchmark::kMillisecond);
BENCHMARK(icosphere)->Arg(5)->Arg(7)->Unit(benchmark::kMillisecond);
