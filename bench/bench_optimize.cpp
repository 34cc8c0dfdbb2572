// §4.6 geometry image optimization on the horse at 64K samples, 25 charts (the paper's Table 1: 84.6 dB
// geometry, 30.8 dB normal PSNR). Counters: PSNR before and after (1M samples each way,
// §3 normals), outer iterations. The zippered MCGIM is built once per process by the pipeline stages.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "build.h"
#include "metrics.h"
#include "reconstruct.h"

namespace {

using namespace mcgim;

struct Case {
  Mesh mesh;
  ZipperedImage zippered;
};

Case makeCase(const std::string& file, int charts, size_t budget) {
  Case c;
  auto m = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/" + file);
  if (!m) {
    std::fprintf(stderr, "%s\n", m.error().message.c_str());
    std::exit(1);
  }
  c.mesh = std::move(*m);
  BuildOptions o;
  o.chartify.charts = charts;
  o.pack.budget = budget;
  Topology topology = buildTopology(c.mesh);
  Charts ch = chartify(c.mesh, topology, o.chartify);
  Atlas atlas = parametrize(c.mesh, ch, o.parametrize);
  auto layout = pack(c.mesh, ch, atlas, o.pack);
  auto sampled = layout ? sample(c.mesh, ch, atlas, *layout, o.sample) : Result<SampledImage>(layout.error());
  auto zippered = sampled ? zipper(c.mesh, topology, ch, *sampled, o.zipper) : Result<ZipperedImage>(sampled.error());
  if (!zippered) {
    std::fprintf(stderr, "%s: %s\n", file.c_str(), zippered.error().message.c_str());
    std::exit(1);
  }
  c.zippered = std::move(*zippered);
  return c;
}

DistanceReport compareImage(const Mesh& reference, const GeometryImage& image) {
  std::vector<uint32_t> vertex_sample;
  Mesh m = reconstructionMesh(image, false, &vertex_sample);
  return compareSurfaces(reference, {}, m, vertexSampleNormals(image, vertex_sample), {});
}

void run(benchmark::State& state, const char* file, int charts, size_t budget) {
  static std::map<std::string, Case> cache;
  auto it = cache.find(file);
  if (it == cache.end()) it = cache.emplace(file, makeCase(file, charts, budget)).first;
  const Case& c = it->second;
  OptimizeOptions o;
  if (const char* s = std::getenv("MCGIM_SMOOTHNESS")) o.smoothness = std::atof(s);
  if (const char* s = std::getenv("MCGIM_OUTER")) o.outer_iterations = std::atoi(s);
  if (const char* s = std::getenv("MCGIM_INNER")) o.inner_iterations = std::atoi(s);
  ZipperedImage out;
  OptimizeReport report;
  for (auto _ : state) out = optimize(c.mesh, c.zippered, o, &report);
  DistanceReport before = compareImage(c.mesh, c.zippered.image), after = compareImage(c.mesh, out.image);
  state.counters["geom_before_dB"] = before.geometry_psnr;
  state.counters["geom_after_dB"] = after.geometry_psnr;
  state.counters["normal_before_dB"] = before.normal_psnr;
  state.counters["normal_after_dB"] = after.normal_psnr;
  state.counters["unique"] = double(report.variables);
  state.counters["outer"] = double(report.energy.size() - 1);
  std::printf("%s energy:", file);
  for (size_t i = 0; i < report.energy.size(); ++i) std::printf(" %.4g (fit %.4g)", report.energy[i], report.fit[i]);
  std::printf("\n");
}

void BM_OptimizeHorse64K(benchmark::State& state) { run(state, "horse.ply", 25, 65536); }
BENCHMARK(BM_OptimizeHorse64K)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

void BM_OptimizeFandisk(benchmark::State& state) { run(state, "fandisk.obj", 25, 65536); }
BENCHMARK(BM_OptimizeFandisk)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
