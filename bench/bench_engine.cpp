// Engine benchmark in Google Benchmark form; the scenes, timer and figures are engine/engine_bench.h
// (also behind `mcgim bench engine`). Manual time = GPU timestamps, one device in one run:
//  - Expand/N: the §3 expansion of an N×N MCGIM into the fixed layout; ExpandCompacted/N: plus compaction;
//    CopySameBytes/N: vkCmdCopyBuffer of the bytes the expansion writes. Goal: Expand within 2× of the copy.
//  - DrawCompacted/N (indirect), DrawCompactedDirect/N (count read back, as renderMcgim draws), DrawFixedLayout/N (6
//  indices per quad with fillers) and
//    DrawIndexed/N (the same triangles from an ordinary indexed vertex buffer): one 1024² shaded frame.
//    Goal: within 5% of DrawIndexed.
//  - DrawTextured/N/filter: the compacted MCGIM in the texture mode with a 4× checker texture (transferred from
//    the MCGIM itself, outside the timing), filter 0 = TextureFilter::Anisotropic (up to 16 taps), 1 = Trilinear:
//    the cost of anisotropic filtering, as a ratio of the two in one run.
// The device is printed in the context header (vulkan_device); MCGIM_DEVICE chooses it. On a shared machine
// run with --benchmark_repetitions=5 and read the "min" aggregate.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>

#include "engine_bench.h"
#include "gpu_texture.h"
#include "synthetic.h"
#include "texture.h"

namespace mcgim {
namespace {

Engine* g_engine = nullptr;
GpuTimer* g_timer = nullptr;

std::map<int, std::unique_ptr<BenchScene>>& scenes() {
  static std::map<int, std::unique_ptr<BenchScene>> cache;  // cleared before the device goes
  return cache;
}

BenchScene* scene(benchmark::State& state) {
  const int n = int(state.range(0));
  auto& cache = scenes();
  if (auto it = cache.find(n); it != cache.end()) return it->second.get();
  auto s = createBenchScene(*g_engine, n);
  if (!s) {
    state.SkipWithError(s.error().message.c_str());
    return nullptr;
  }
  return (cache[n] = std::move(*s)).get();
}

template <class F>
void runTimed(benchmark::State& state, F&& record) {
  for (auto _ : state) {
    Result<double> s = g_timer->time(record);
    if (!s) {
      state.SkipWithError(s.error().message.c_str());
      return;
    }
    state.SetIterationTime(*s);
  }
}

void Expand(benchmark::State& state) {
  BenchScene* s = scene(state);
  if (!s) return;
  runTimed(state, [&](VkCommandBuffer cmd) { recordExpandFixed(cmd, *g_engine->expand, *s->mcgim); });
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(s->copy_dst.size));
  state.counters["bands"] = double(s->mcgim->bands.size());
}

void ExpandCompacted(benchmark::State& state) {
  BenchScene* s = scene(state);
  if (!s) return;
  if (!s->mcgim->compacted) return state.SkipWithError("index buffer exceeds one storage range: not compacted");
  runTimed(state, [&](VkCommandBuffer cmd) { recordExpand(cmd, *g_engine->expand, *s->mcgim); });
}

void CopySameBytes(benchmark::State& state) {
  BenchScene* s = scene(state);
  if (!s) return;
  runTimed(state, [&](VkCommandBuffer cmd) { s->recordCopy(cmd); });
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(s->copy_dst.size));
}

enum class DrawKind { Compacted, CompactedDirect, FixedLayout, Ordinary };

void drawFrame(benchmark::State& state, DrawKind kind) {
  BenchScene* s = scene(state);
  if (!s) return;
  if (kind == DrawKind::Compacted && !s->mcgim->compacted) return state.SkipWithError("not compacted");
  DrawInput input = kind == DrawKind::Ordinary ? s->ordinary() : drawInput(*s->mcgim, kind == DrawKind::FixedLayout);
  if (kind == DrawKind::CompactedDirect) {
    auto count = readCompactIndexCount(*g_engine->device, *s->mcgim);
    if (!count) return state.SkipWithError(count.error().message.c_str());
    input.index_count = *count;
    input.indirect = VK_NULL_HANDLE;
  }
  runTimed(state, [&](VkCommandBuffer cmd) { s->recordFrame(cmd, *g_engine->render, input); });
  state.counters["triangles"] = double(s->ordinary_index_count / 3);
}

std::map<std::pair<int, int>, std::unique_ptr<GpuTexture>>& textures() {
  static std::map<std::pair<int, int>, std::unique_ptr<GpuTexture>> cache;  // cleared before the device goes
  return cache;
}

// The scene's 4× checker texture, per size and filter (uploaded once).
GpuTexture* checkerTexture(benchmark::State& state, BenchScene& s, TextureFilter filter) {
  auto& cache = textures();
  auto key = std::make_pair(s.size, int(filter));
  if (auto it = cache.find(key); it != cache.end()) return it->second.get();
  TextureOptions o;
  o.scale = 4;
  o.signal = TextureSignal::Checker;
  auto level0 = transferTexture(syntheticHeightField(s.size), Mesh{}, RgbaImage{}, o);
  if (!level0) return state.SkipWithError(level0.error().message.c_str()), nullptr;
  auto t = uploadTexture(*g_engine->device, *g_engine->render, mcgimMipChain(*level0), TextureAddress::Clamp, filter);
  if (!t) return state.SkipWithError(t.error().message.c_str()), nullptr;
  return (cache[key] = std::move(*t)).get();
}

void DrawTextured(benchmark::State& state) {
  BenchScene* s = scene(state);
  if (!s) return;
  const TextureFilter filter = state.range(1) == 0 ? TextureFilter::Anisotropic : TextureFilter::Trilinear;
  GpuTexture* t = checkerTexture(state, *s, filter);
  if (!t) return;
  DrawInput input = texturedDrawInput(*s->mcgim, *t, 4);
  runTimed(state, [&](VkCommandBuffer cmd) { s->recordFrame(cmd, *g_engine->render, input, RenderMode::Texture); });
  state.counters["taps"] = double(t->max_anisotropy);
}

void DrawCompacted(benchmark::State& state) { drawFrame(state, DrawKind::Compacted); }
void DrawCompactedDirect(benchmark::State& state) { drawFrame(state, DrawKind::CompactedDirect); }
void DrawFixedLayout(benchmark::State& state) { drawFrame(state, DrawKind::FixedLayout); }
void DrawIndexed(benchmark::State& state) { drawFrame(state, DrawKind::Ordinary); }

double minimum(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }
#define MCGIM_SIZES                   \
  ->Arg(256)                          \
      ->Arg(512)                      \
      ->Arg(1000)                     \
      ->Arg(1024)                     \
      ->Arg(2048)                     \
      ->UseManualTime()               \
      ->Unit(benchmark::kMillisecond) \
      ->ComputeStatistics("min", minimum)
BENCHMARK(Expand) MCGIM_SIZES;
BENCHMARK(ExpandCompacted) MCGIM_SIZES;
BENCHMARK(CopySameBytes) MCGIM_SIZES;
BENCHMARK(DrawCompacted) MCGIM_SIZES;
BENCHMARK(DrawCompactedDirect) MCGIM_SIZES;
BENCHMARK(DrawFixedLayout) MCGIM_SIZES;
BENCHMARK(DrawIndexed) MCGIM_SIZES;
BENCHMARK(DrawTextured)
    ->ArgsProduct({{256, 512, 1024}, {0, 1}})
    ->ArgNames({"n", "trilinear"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->ComputeStatistics("min", minimum);

}  // namespace
}  // namespace mcgim

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  auto engine = mcgim::createEngine(mcgim::DeviceOptions{});
  if (!engine) {
    std::fprintf(stderr, "bench_engine: %s\n", engine.error().message.c_str());
    return 1;
  }
  mcgim::g_engine = engine->get();
  auto timer = mcgim::GpuTimer::create(*mcgim::g_engine->device);
  if (!timer) {
    std::fprintf(stderr, "bench_engine: %s\n", timer.error().message.c_str());
    return 1;
  }
  mcgim::g_timer = timer->get();
  benchmark::AddCustomContext("vulkan_device", mcgim::g_engine->device->name());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  mcgim::textures().clear();
  mcgim::scenes().clear();
  return 0;
}
