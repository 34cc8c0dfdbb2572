// MCGIM files, §3 reconstruction, export and watertightness on synthetic images of growing size.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "export.h"
#include "mcgim_file.h"
#include "procedural.h"
#include "reconstruct.h"
#include "synthetic.h"

namespace {

using namespace mcgim;

// A cube sphere of about n² samples per chart: (3n+2)×(2n+1) samples, 12(n-1)² triangles.
void setCounters(benchmark::State& state, const GeometryImage& image) {
  state.counters["samples"] = double(image.size());
  state.counters["samples/s"] = benchmark::Counter(double(image.size()), benchmark::Counter::kIsIterationInvariantRate);
}

std::string tempPath(const char* name) { return (std::filesystem::temp_directory_path() / name).string(); }

void BM_Reconstruct(benchmark::State& state) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(reconstruct(image));
  setCounters(state, image);
}
BENCHMARK(BM_Reconstruct)->Arg(64)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_MeasureReconstruction(benchmark::State& state) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(measureReconstruction(image));
  setCounters(state, image);
}
BENCHMARK(BM_MeasureReconstruction)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_MeasureWatertightness(benchmark::State& state) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  const MeshStats reference = measureMesh(makeIcosphere(1));
  for (auto _ : state) benchmark::DoNotOptimize(measureWatertightness(image, reference));
  setCounters(state, image);
}
BENCHMARK(BM_MeasureWatertightness)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_WriteMcgim(benchmark::State& state) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  const std::string path = tempPath("mcgim_bench_image.exr");
  for (auto _ : state)
    if (!writeMcgim(image, path).ok()) state.SkipWithError("write failed");
  state.counters["bytes"] = double(std::filesystem::file_size(path));
  setCounters(state, image);
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteMcgim)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_ReadMcgim(benchmark::State& state) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  const std::string path = tempPath("mcgim_bench_image_read.exr");
  if (!writeMcgim(image, path).ok()) state.SkipWithError("write failed");
  for (auto _ : state) {
    Result<GeometryImage> r = readMcgim(path);
    if (!r.ok()) state.SkipWithError("read failed");
    benchmark::DoNotOptimize(r);
  }
  setCounters(state, image);
  std::filesystem::remove(path);
}
BENCHMARK(BM_ReadMcgim)->Arg(256)->Unit(benchmark::kMillisecond);

void BM_Export(benchmark::State& state, const char* ext) {
  const GeometryImage image = syntheticSphere(int(state.range(0)));
  const std::string path = tempPath((std::string("mcgim_bench_image") + ext).c_str());
  for (auto _ : state)
    if (!exportReconstruction(image, path).ok()) state.SkipWithError("export failed");
  state.counters["bytes"] = double(std::filesystem::file_size(path));
  setCounters(state, image);
  std::filesystem::remove(path);
}
BENCHMARK_CAPTURE(BM_Export, ply, ".ply")->Arg(256)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Export, obj, ".obj")->Arg(256)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Export, glb, ".glb")->Arg(256)->Unit(benchmark::kMillisecond);

}  // namespace
