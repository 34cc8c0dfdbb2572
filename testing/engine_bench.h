// Engine performance figures, shared by bench/bench_engine.cpp (Google Benchmark) and the CLI's
// `mcgim bench engine`: GPU-timestamp times (wall clock on a CPU device), on one device in one run, of
//  - the §3 expansion of an N×N MCGIM (syntheticHeightField(N)) into the fixed layout, and with compaction,
//    against a plain vkCmdCopyBuffer of the bytes the expansion writes (vertex + fixed index buffers);
//  - one frame (clear + draw, shaded) of the expanded MCGIM as the renderer draws it (compacted, indirect),
//    of the fixed 6-per-quad layout with its fillers, and of the same triangles from an ordinary indexed
//    vertex buffer (only the referenced vertices, built on the CPU).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "renderer.h"

namespace mcgim {

// Two timestamps around recorded work. ErrorCode::Vulkan when the queue has no timestamps.
class GpuTimer {
 public:
  ~GpuTimer();
  static Result<std::unique_ptr<GpuTimer>> create(Device& device);
  // GPU seconds between the start and the end of `record`, submitted alone and waited for. On a CPU device
  // (lavapipe) the timestamps do not bracket the work (a 234 MB copy measured 0.05 ms), so there it is the
  // wall-clock time of the submission and the wait.
  Result<double> time(const std::function<void(VkCommandBuffer)>& record);
  bool wallClock() const { return wall_clock_; }

 private:
  Device* device_ = nullptr;
  bool wall_clock_ = false;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  double period_ns_ = 1;
  uint64_t mask_ = ~0ull;
};

// One N×N benchmark MCGIM on the GPU, expanded, with its ordinary indexed copy and a frame target.
struct BenchScene {
  int size = 0;
  std::unique_ptr<GpuMcgim> mcgim;
  Buffer copy_dst;  // vertex + fixed index bytes
  Buffer ordinary_vertices, ordinary_indices;
  uint32_t ordinary_index_count = 0;
  std::unique_ptr<RenderTarget> target;
  Camera camera;

  DrawInput ordinary() const {
    return {ordinary_vertices.buffer, ordinary_indices.buffer, ordinary_index_count, mcgim->chart_count};
  }
  void recordCopy(VkCommandBuffer cmd) const;
  void recordFrame(VkCommandBuffer cmd, const RenderPipelines& pipelines, const DrawInput& input,
                   RenderMode mode = RenderMode::Shaded) const;
};
Result<std::unique_ptr<BenchScene>> createBenchScene(Engine& engine, int size, uint32_t frame_size = 1024);

struct EngineBenchOptions {
  std::vector<int> sizes{256, 512, 1024, 2048};
  int repetitions = 5;  // each figure is the minimum (the least disturbed run)
  uint32_t frame_size = 1024;
};

struct EngineBenchRow {
  int size = 0;
  size_t triangles = 0, fixed_indices = 0;
  bool compacted = false;
  double expand_ms = 0, expand_compacted_ms = 0, copy_ms = 0;
  double draw_compacted_ms = 0, draw_fixed_ms = 0, draw_ordinary_ms = 0;

  // The table's ratios: nothing where the divisor is 0 or the dividend unmeasured (no compaction).
  std::optional<double> expandPerCopy() const;
  std::optional<double> compactedPerOrdinary() const;
  std::optional<double> fixedPerOrdinary() const;
};

// The goals the table states: expand/copy (fixed layout) and draw/ordinary at most these.
constexpr double kExpandPerCopyGoal = 2, kDrawPerOrdinaryGoal = 1.05;

struct EngineBenchReport {
  std::string device;
  std::string clock = "GPU timestamps";  // or "wall clock" on a CPU device (GpuTimer::time)
  std::vector<EngineBenchRow> rows;
};

Result<EngineBenchReport> benchmarkEngine(Engine& engine, const EngineBenchOptions& options = {},
                                          Progress& progress = nullProgress());
// A fixed-width table with the ratios (0 where there is none) against the goals (kExpandPerCopyGoal,
// kDrawPerOrdinaryGoal).
std::string formatEngineBench(const EngineBenchReport& report);

}  // namespace mcgim
