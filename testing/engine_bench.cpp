#include "engine_bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "synthetic.h"

namespace mcgim {

GpuTimer::~GpuTimer() {
  if (device_ && pool_) vkDestroyQueryPool(device_->device, pool_, nullptr);
}

Result<std::unique_ptr<GpuTimer>> GpuTimer::create(Device& device) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &count, families.data());
  const uint32_t bits = device.queue_family < count ? families[device.queue_family].timestampValidBits : 0;
  if (bits == 0 || device.properties.limits.timestampPeriod <= 0)
    return makeError(ErrorCode::Vulkan, device.name() + ": the queue has no timestamps");
  auto t = std::unique_ptr<GpuTimer>(new GpuTimer());
  t->device_ = &device;
  t->period_ns_ = device.properties.limits.timestampPeriod;
  t->mask_ = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
  t->wall_clock_ = device.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = 2;
  VK_CHECK(vkCreateQueryPool(device.device, &info, nullptr, &t->pool_));
  return t;
}

Result<double> GpuTimer::time(const std::function<void(VkCommandBuffer)>& record) {
  const auto start = std::chrono::steady_clock::now();
  Status st = submitAndWait(*device_, [&](VkCommandBuffer cmd) {
    vkCmdResetQueryPool(cmd, pool_, 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, pool_, 0);
    record(cmd);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_, 1);
  });
  if (!st) return st.error();
  if (wall_clock_) return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  uint64_t ts[2] = {0, 0};
  VK_CHECK(vkGetQueryPoolResults(device_->device, pool_, 0, 2, sizeof(ts), ts, sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  return double((ts[1] - ts[0]) & mask_) * period_ns_ * 1e-9;
}

void BenchScene::recordCopy(VkCommandBuffer cmd) const {
  VkBufferCopy v{0, 0, mcgim->vertices.size};
  VkBufferCopy i{0, mcgim->vertices.size, mcgim->indices.size};
  vkCmdCopyBuffer(cmd, mcgim->vertices.buffer, copy_dst.buffer, 1, &v);
  vkCmdCopyBuffer(cmd, mcgim->indices.buffer, copy_dst.buffer, 1, &i);
}

void BenchScene::recordFrame(VkCommandBuffer cmd, const RenderPipelines& pipelines, const DrawInput& input,
                             RenderMode mode) const {
  recordBeginRendering(cmd, *target);
  recordDraw(cmd, pipelines, input, mode, camera, target->width, target->height);
  vkCmdEndRendering(cmd);
}

Result<std::unique_ptr<BenchScene>> createBenchScene(Engine& engine, int size, uint32_t frame_size) {
  Device& dev = *engine.device;
  auto scene = std::make_unique<BenchScene>();
  scene->size = size;
  GeometryImage image = syntheticHeightField(size);
  auto m = uploadMcgim(dev, *engine.expand, image);
  if (!m) return m.error();
  scene->mcgim = std::move(*m);
  Status st = expand(dev, *engine.expand, *scene->mcgim);
  if (!st) return st.error();
  auto copy = createBuffer(dev, scene->mcgim->vertices.size + scene->mcgim->indices.size,
                           VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!copy) return copy.error();
  scene->copy_dst = std::move(*copy);

  auto data = readExpanded(dev, *scene->mcgim);
  if (!data) return data.error();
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
  if (indices.empty()) return makeError(ErrorCode::Internal, "benchmark MCGIM has no triangles");
  scene->ordinary_index_count = uint32_t(indices.size());
  auto ov = createBuffer(dev, vertices.size() * sizeof(gpu::GpuVertex),
                         VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!ov) return ov.error();
  scene->ordinary_vertices = std::move(*ov);
  auto oi = createBuffer(dev, indices.size() * sizeof(uint32_t),
                         VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Device);
  if (!oi) return oi.error();
  scene->ordinary_indices = std::move(*oi);
  st = uploadBuffer(dev, scene->ordinary_vertices, vertices.data(), vertices.size() * sizeof(gpu::GpuVertex));
  if (st) st = uploadBuffer(dev, scene->ordinary_indices, indices.data(), indices.size() * sizeof(uint32_t));
  if (!st) return st.error();
  auto target = createRenderTarget(dev, frame_size, frame_size);
  if (!target) return target.error();
  scene->target = std::move(*target);
  scene->camera = frameBox(scene->mcgim->bounds, 1.0);
  return scene;
}

Result<EngineBenchReport> benchmarkEngine(Engine& engine, const EngineBenchOptions& options, Progress& progress) {
  auto timer = GpuTimer::create(*engine.device);
  if (!timer) return timer.error();
  EngineBenchReport report;
  report.device = engine.device->name();
  if ((*timer)->wallClock()) report.clock = "wall clock";
  progress.stage("bench engine");
  for (size_t k = 0; k < options.sizes.size(); ++k) {
    auto scene = createBenchScene(engine, options.sizes[k], options.frame_size);
    if (!scene) return scene.error();
    const BenchScene& s = **scene;
    EngineBenchRow row;
    row.size = s.size;
    row.triangles = s.ordinary_index_count / 3;
    row.fixed_indices = s.mcgim->index_count;
    row.compacted = s.mcgim->compacted;
    auto best = [&](const std::function<void(VkCommandBuffer)>& record, double* out) -> Status {
      double ms = 1e300;
      for (int r = 0; r < std::max(1, options.repetitions); ++r) {
        Result<double> t = (*timer)->time(record);
        if (!t) return t.error();
        ms = std::min(ms, *t * 1e3);
      }
      *out = ms;
      return okStatus();
    };
    const DrawInput compacted = drawInput(*s.mcgim), fixed = drawInput(*s.mcgim, true), ordinary = s.ordinary();
    Status st = best([&](VkCommandBuffer c) { recordExpandFixed(c, *engine.expand, *s.mcgim); }, &row.expand_ms);
    if (st && row.compacted)
      st = best([&](VkCommandBuffer c) { recordExpand(c, *engine.expand, *s.mcgim); }, &row.expand_compacted_ms);
    if (st) st = best([&](VkCommandBuffer c) { s.recordCopy(c); }, &row.copy_ms);
    if (st && row.compacted)
      st = best([&](VkCommandBuffer c) { s.recordFrame(c, *engine.render, compacted); }, &row.draw_compacted_ms);
    if (st) st = best([&](VkCommandBuffer c) { s.recordFrame(c, *engine.render, fixed); }, &row.draw_fixed_ms);
    if (st) st = best([&](VkCommandBuffer c) { s.recordFrame(c, *engine.render, ordinary); }, &row.draw_ordinary_ms);
    if (!st) return st.error();
    report.rows.push_back(row);
    progress.update(double(k + 1) / double(options.sizes.size()));
  }
  return report;
}

namespace {

std::optional<double> ratio(double a, double b) { return b > 0 ? std::optional<double>(a / b) : std::nullopt; }

}  // namespace

std::optional<double> EngineBenchRow::expandPerCopy() const { return ratio(expand_ms, copy_ms); }
std::optional<double> EngineBenchRow::compactedPerOrdinary() const {
  return compacted ? ratio(draw_compacted_ms, draw_ordinary_ms) : std::nullopt;
}
std::optional<double> EngineBenchRow::fixedPerOrdinary() const { return ratio(draw_fixed_ms, draw_ordinary_ms); }

std::string formatEngineBench(const EngineBenchReport& report) {
  std::string out = "device: " + report.device + " (" + report.clock + ", minimum of the repetitions, ms)\n";
  char line[512];
  std::snprintf(line, sizeof line, "%6s %10s %9s %9s %9s %8s %10s %10s %10s %9s %9s\n", "N", "triangles", "expand",
                "+compact", "copy", "exp/copy", "draw_cmp", "draw_fixed", "draw_ord", "cmp/ord", "fixed/ord");
  out += line;
  for (const EngineBenchRow& r : report.rows) {
    std::snprintf(line, sizeof line, "%6d %10zu %9.3f %9.3f %9.3f %8.2f %10.3f %10.3f %10.3f %9.3f %9.3f\n", r.size,
                  r.triangles, r.expand_ms, r.expand_compacted_ms, r.copy_ms, r.expandPerCopy().value_or(0),
                  r.draw_compacted_ms, r.draw_fixed_ms, r.draw_ordinary_ms, r.compactedPerOrdinary().value_or(0),
                  r.fixedPerOrdinary().value_or(0));
    out += line;
  }
  std::snprintf(line, sizeof line, "goals: expand/copy <= %g (fixed layout), draw/ordinary <= %g\n", kExpandPerCopyGoal,
                kDrawPerOrdinaryGoal);
  return out + line;
}

}  // namespace mcgim
