// Engine benchmark (issue 8), all on one device in one run, timed with GPU timestamps (manual time):
//  - Expand/N: the §3 compute expansion of an N×N MCGIM (syntheticHeightField(N)) into the fixed layout,
//    ExpandCompacted/N: the same plus the three compaction passes, against
//    CopySameBytes/N: vkCmdCopyBuffer of the bytes the expansion writes (vertex + index buffers). Goal: ≤ 2×.
//  - DrawCompacted/N: one frame (clear + draw, 1024×1024, shaded) of the expanded MCGIM as the renderer draws
//    it (vertex per sample, compacted indices, indirect), DrawFixedLayout/N: the 6-per-quad layout with its
//    fillers, against DrawIndexed/N: the same triangles from an ordinary indexed vertex buffer (only
//    referenced vertices, CPU-built). Goal: within 5%.
// The device is printed in the context header (vulkan_device); MCGIM_DEVICE chooses it.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>

#include "expand.h"
#include "renderer.h"
#include "synthetic.h"

namespace mcgim {
namespace {

constexpr uint32_t kFrameSize = 1024;

Engine* g_engine = nullptr;
struct Fixture;
std::map<int, std::unique_ptr<Fixture>>& fixtures();

struct Fixture {
  std::unique_ptr<GpuMcgim> mcgim;
  Buffer copy_dst;                       // vertex + index bytes
  Buffer compact_vertices, compact_indices;
  uint32_t compact_index_count = 0;
  std::unique_ptr<RenderTarget> target;
  Camera camera;
};

struct Timer {
  VkQueryPool pool = VK_NULL_HANDLE;
  double period_ns = 1;
};

Timer& timer() {
  static Timer timer_ = [] {
    Timer t;
    VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = 2;
    if (vkCreateQueryPool(g_engine->device->device, &info, nullptr, &t.pool) != VK_SUCCESS) t.pool = VK_NULL_HANDLE;
    t.period_ns = g_engine->device->properties.limits.timestampPeriod;
    return t;
  }();
  return timer_;
}

// Runs `record` between two timestamps; returns GPU seconds, or a negative value on failure.
template <class F>
double timeOnGpu(F&& record) {
  Timer& t = timer();
  Status st = submitAndWait(*g_engine->device, [&](VkCommandBuffer cmd) {
    vkCmdResetQueryPool(cmd, t.pool, 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, t.pool, 0);
    record(cmd);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, t.pool, 1);
  });
  if (!st) return -1;
  uint64_t ts[2] = {0, 0};
  if (vkGetQueryPoolResults(g_engine->device->device, t.pool, 0, 2, sizeof(ts), ts, sizeof(uint64_t),
                            VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS)
    return -1;
  return double(ts[1] - ts[0]) * t.period_ns * 1e-9;
}

std::map<int, std::unique_ptr<Fixture>>& fixtures() {
  static std::map<int, std::unique_ptr<Fixture>> cache;  // cleared before the device goes
  return cache;
}

Fixture* fixture(int n, std::string* error) {
  auto& cache = fixtures();
  auto it = cache.find(n);
  if (it != cache.end()) return it->second.get();
  Device& dev = *g_engine->device;
  auto f = std::make_unique<Fixture>();
  GeometryImage image = syntheticHeightField(n);
  auto m = uploadMcgim(dev, *g_engine->expand, image);
  if (!m) return *error = m.error().message, nullptr;
  f->mcgim = std::move(*m);
  Status st = expand(dev, *g_engine->expand, *f->mcgim);
  if (!st) return *error = st.error().message, nullptr;
  auto copy = createBuffer(dev, f->mcgim->vertices.size + f->mcgim->indices.size, VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                           MemoryUse::Device);
  if (!copy) return *error = copy.error().message, nullptr;
  f->copy_dst = std::move(*copy);

  auto data = readExpanded(dev, *f->mcgim);
  if (!data) return *error = data.error().message, nullptr;
  std::vector<uint32_t> remap(data->vertices.size(), ~0u);
  std::vector<gpu::GpuVertex> vertices;
  std::vector<uint32_t> indices;
  for (const auto& t : nonDegenerateTriangles(data->indices))
    for (uint32_t v : t) {
      if (remap[v] == ~0u) {
        remap[v] = uint32_t(vertices.size());
        vertices.push_back(data->vertices[v]);
      }
      indices.push_back(remap[v]);
    }
  f->compact_index_count = uint32_t(indices.size());
  auto cv = createBuffer(dev, vertices.size() * sizeof(gpu::GpuVertex),
                         VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  auto ci = createBuffer(dev, indices.size() * sizeof(uint32_t),
                         VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!cv || !ci) return *error = "compact buffers: allocation failed", nullptr;
  f->compact_vertices = std::move(*cv);
  f->compact_indices = std::move(*ci);
  if (!uploadBuffer(dev, f->compact_vertices, vertices.data(), vertices.size() * sizeof(gpu::GpuVertex)) ||
      !uploadBuffer(dev, f->compact_indices, indices.data(), indices.size() * sizeof(uint32_t)))
    return *error = "compact buffers: upload failed", nullptr;
  auto target = createRenderTarget(dev, kFrameSize, kFrameSize);
  if (!target) return *error = target.error().message, nullptr;
  f->target = std::move(*target);
  f->camera = frameBox(f->mcgim->bounds, 1.0);
  Fixture* raw = f.get();
  cache[n] = std::move(f);
  return raw;
}

template <class F>
void runTimed(benchmark::State& state, F&& record) {
  for (auto _ : state) {
    double s = timeOnGpu(record);
    if (s < 0) {
      state.SkipWithError("GPU submission failed");
      return;
    }
    state.SetIterationTime(s);
  }
}

void Expand(benchmark::State& state) {
  std::string error;
  Fixture* f = fixture(int(state.range(0)), &error);
  if (!f) return state.SkipWithError(error.c_str());
  runTimed(state, [&](VkCommandBuffer cmd) { recordExpandFixed(cmd, *g_engine->expand, *f->mcgim); });
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(f->mcgim->vertices.size + f->mcgim->indices.size));
  state.counters["bands"] = double(f->mcgim->bands.size());
}

void ExpandCompacted(benchmark::State& state) {
  std::string error;
  Fixture* f = fixture(int(state.range(0)), &error);
  if (!f) return state.SkipWithError(error.c_str());
  if (!f->mcgim->compacted) return state.SkipWithError("index buffer exceeds one storage range: not compacted");
  runTimed(state, [&](VkCommandBuffer cmd) { recordExpand(cmd, *g_engine->expand, *f->mcgim); });
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(f->mcgim->vertices.size + f->mcgim->indices.size));
}

void CopySameBytes(benchmark::State& state) {
  std::string error;
  Fixture* f = fixture(int(state.range(0)), &error);
  if (!f) return state.SkipWithError(error.c_str());
  runTimed(state, [&](VkCommandBuffer cmd) {
    VkBufferCopy v{0, 0, f->mcgim->vertices.size};
    VkBufferCopy i{0, f->mcgim->vertices.size, f->mcgim->indices.size};
    vkCmdCopyBuffer(cmd, f->mcgim->vertices.buffer, f->copy_dst.buffer, 1, &v);
    vkCmdCopyBuffer(cmd, f->mcgim->indices.buffer, f->copy_dst.buffer, 1, &i);
  });
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(f->copy_dst.size));
}

enum class DrawKind { Compacted, FixedLayout, Ordinary };

void drawFrame(benchmark::State& state, DrawKind kind) {
  std::string error;
  Fixture* f = fixture(int(state.range(0)), &error);
  if (!f) return state.SkipWithError(error.c_str());
  if (kind == DrawKind::Compacted && !f->mcgim->compacted) return state.SkipWithError("not compacted");
  DrawInput input = kind == DrawKind::Ordinary
                        ? DrawInput{f->compact_vertices.buffer, f->compact_indices.buffer, f->compact_index_count,
                                    f->mcgim->chart_count}
                        : drawInput(*f->mcgim, kind == DrawKind::FixedLayout);
  runTimed(state, [&](VkCommandBuffer cmd) {
    recordBeginRendering(cmd, *f->target);
    recordDraw(cmd, *g_engine->render, input, RenderMode::Shaded, f->camera, kFrameSize, kFrameSize);
    vkCmdEndRendering(cmd);
  });
  state.counters["triangles"] = double(f->compact_index_count / 3);
  state.counters["indices"] = double(input.index_count);
}

void DrawCompacted(benchmark::State& state) { drawFrame(state, DrawKind::Compacted); }
void DrawFixedLayout(benchmark::State& state) { drawFrame(state, DrawKind::FixedLayout); }
void DrawIndexed(benchmark::State& state) { drawFrame(state, DrawKind::Ordinary); }

// With --benchmark_repetitions=N the "min" aggregate is the least disturbed figure on a shared machine.
double minimum(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }
#define MCGIM_SIZES                                                                                 \
  ->Arg(256)->Arg(512)->Arg(1024)->Arg(2048)->UseManualTime()->Unit(benchmark::kMillisecond)        \
      ->ComputeStatistics("min", minimum)
BENCHMARK(Expand) MCGIM_SIZES;
BENCHMARK(ExpandCompacted) MCGIM_SIZES;
BENCHMARK(CopySameBytes) MCGIM_SIZES;
BENCHMARK(DrawCompacted) MCGIM_SIZES;
BENCHMARK(DrawFixedLayout) MCGIM_SIZES;
BENCHMARK(DrawIndexed) MCGIM_SIZES;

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
  if (mcgim::g_engine->device->properties.limits.timestampPeriod <= 0) {
    std::fprintf(stderr, "bench_engine: %s has no timestamps\n", mcgim::g_engine->device->name().c_str());
    return 1;
  }
  benchmark::AddCustomContext("vulkan_device", mcgim::g_engine->device->name());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  mcgim::fixtures().clear();
  vkDestroyQueryPool(mcgim::g_engine->device->device, mcgim::timer().pool, nullptr);
  return 0;
}
