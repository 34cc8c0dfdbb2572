// §4.4 sampling and §4.5 zippering time on the horse at budgets 16K/64K/256K with 25 charts (upstream stages
// run once, outside the timing, through build() so that charts too coarse at the common scale are enlarged as
// `mcgim build` enlarges them). Counters: image size, defined, cut-node and unified samples, repairs,
// watertight (1/0), and geometry/normal PSNR of the zippered (unoptimized) image against the horse.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>

#include "build.h"
#include "chartify.h"
#include "metrics.h"
#include "pack.h"
#include "parametrize.h"
#include "reconstruct.h"
#include "zipper.h"

namespace mcgim {
namespace {

struct Prepared {
  Mesh mesh;
  Topology topology;
  Charts charts;
  Atlas atlas;
  std::optional<Layout> layout;
  std::string error;
};

const Prepared& prepared(size_t budget) {
  static std::map<size_t, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[budget];
  if (slot) return *slot;
  slot = std::make_unique<Prepared>();
  Prepared& p = *slot;
  auto mesh = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
  if (!mesh) {
    p.error = mesh.error().message;
    return p;
  }
  p.mesh = std::move(*mesh);
  BuildOptions o;
  o.chartify.charts = 25;
  o.pack.budget = budget;
  o.optimize_enabled = false;
  BuildArtifacts a;
  auto image = build(p.mesh, o, nullProgress(), nullptr, &a);
  if (!image) {
    p.error = image.error().message;
    return p;
  }
  p.topology = std::move(a.topology);
  p.charts = std::move(a.charts);
  p.atlas = std::move(a.atlas);
  p.layout = std::move(a.layout);
  return p;
}

void BM_HorseSampleZipper(benchmark::State& state) {
  const Prepared& p = prepared(size_t(state.range(0)));
  if (!p.layout) {
    state.SkipWithError(p.error.c_str());
    return;
  }
  ZipperedImage last;
  for (auto _ : state) {
    auto sampled = sample(p.mesh, p.charts, p.atlas, *p.layout);
    if (!sampled) {
      state.SkipWithError(sampled.error().message.c_str());
      return;
    }
    auto zippered = zipper(p.mesh, p.topology, p.charts, *sampled);
    if (!zippered) {
      state.SkipWithError(zippered.error().message.c_str());
      return;
    }
    last = std::move(*zippered);
    benchmark::DoNotOptimize(last.image.position.data());
  }
  Watertightness w = measureWatertightness(last.image, measureMesh(p.mesh));
  Mesh approx = reconstructionMesh(last.image, true);
  DistanceReport d = compareSurfaces(p.mesh, {}, approx, {});
  state.counters["width"] = last.image.width;
  state.counters["height"] = last.image.height;
  state.counters["defined"] = double(countDefined(last.image));
  state.counters["cut_node_samples"] = double(last.cut_node_samples);
  state.counters["unified"] = double(last.unified_samples);
  state.counters["repaired"] = double(last.repaired_samples);
  state.counters["watertight"] = w.watertight ? 1 : 0;
  state.counters["geometry_psnr"] = d.geometry_psnr;
  state.counters["normal_psnr"] = d.normal_psnr;
  if (!w.watertight) std::fprintf(stderr, "budget %ld: %s\n", long(state.range(0)), w.reason.c_str());
}
BENCHMARK(BM_HorseSampleZipper)->Arg(16384)->Arg(65536)->Arg(262144)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace mcgim
