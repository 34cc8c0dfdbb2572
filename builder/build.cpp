// The builder pipeline (§4): chartify → parametrize → pack → sample → zipper → optimize, each stage a pure
// function of the earlier stages' outputs. What build does when a stage refuses is in remedies.h.
#include "build.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <sstream>
#include <utility>

#include "remedies.h"

namespace mcgim {

using detail::StageClock;

SeedChoice chooseSeed(const Mesh& mesh, const Topology& topology, const BuildOptions& options, Progress& progress) {
  SeedChoice best;
  for (int k = 0; k < std::max(1, options.seed_tries) && !progress.cancelled(); ++k) {
    SeedChoice c;
    ChartifyOptions co = options.chartify;
    co.seed = c.seed = options.chartify.seed + uint64_t(k);
    c.charts = chartify(mesh, topology, co, progress);
    c.atlas = parametrize(mesh, c.charts, options.parametrize, progress, &c.maps);
    SeedTry t{co.seed, 0, 0};
    if (auto packed = pack(mesh, c.charts, c.atlas, options.pack, progress)) {
      t.defined_samples = packed->defined_samples;
      t.packing_efficiency = packed->packing_efficiency;
      c.layout = std::move(*packed);
    }
    best.tries.push_back(t);
    const size_t best_defined = best.layout ? best.layout->defined_samples : 0;
    if (k == 0 || t.defined_samples > best_defined) {
      c.tries = std::move(best.tries);
      best = std::move(c);
    }
  }
  return best;
}

std::string describeOptions(const BuildOptions& o) {
  std::ostringstream s;
  s << "charts=" << o.chartify.charts << " lambda=" << o.chartify.lambda << " seed=" << o.chartify.seed
    << " budget=" << o.pack.budget << " orientations=" << o.pack.orientations << " max_aspect=" << o.pack.max_aspect
    << " optimize=" << (o.optimize_enabled ? 1 : 0) << " close_holes=" << o.close_holes.min_samples;
  return s.str();
}

std::string describeAllOptions(const BuildOptions& o) {
  std::ostringstream s;
  s << describeOptions(o) << " auto_charts=" << o.auto_charts << " levels=" << o.levels << " seeds=" << o.seed_tries
    << " smooth=" << o.chartify.smooth_boundaries << " grow=" << o.pack.grow_charts
    << " grow_loss=" << o.pack.grow_stretch_loss << " outer=" << o.optimize.outer_iterations
    << " inner=" << o.optimize.inner_iterations << " smoothness=" << o.optimize.smoothness
    << " regularize=" << o.optimize.regularize_iterations << " coarse_outer=" << o.coarse_outer_iterations
    << " coarse_tries=" << o.coarse_budget_tries << " error_samples=" << o.level_error_samples
    << " search=" << o.budget_search_seconds;
  return s.str();
}

namespace {

// Charts split at most this many times when a chart is sampled across a uv gap (Remedy::Split).
constexpr int kMaxSplits = 4;

// §4.1's output beyond the charts: with seed_tries > 1, the winning seed's atlas and packing.
struct Charted {
  uint64_t seed = 0;
  std::optional<Atlas> atlas;
  std::optional<Layout> layout;
  ParamCache maps;  // chart maps kept for the charts a split leaves unchanged
};

// §4.1: the topology and the charts (seed_tries > 1: the best of several seeds, chooseSeed).
Charted chartifyStage(const Mesh& mesh, const BuildOptions& options, BuildArtifacts& a, BuildReport* report,
                      Progress& progress) {
  Charted c;
  c.seed = options.chartify.seed;
  if (options.seed_tries > 1) {
    SeedChoice choice;
    {
      StageClock clock(report, progress, "seeds");
      a.topology = buildTopology(mesh);
      choice = chooseSeed(mesh, a.topology, options, progress);
    }
    c.seed = choice.seed;
    a.charts = std::move(choice.charts);
    c.atlas = std::move(choice.atlas);
    c.layout = std::move(choice.layout);
    c.maps = std::move(choice.maps);
    if (report) report->seed_tries = std::move(choice.tries);
  } else {
    StageClock clock(report, progress, "chartify");
    a.topology = buildTopology(mesh);
    a.charts = chartify(mesh, a.topology, options.chartify, progress);
  }
  if (report) report->seed = c.seed;
  return c;
}

// §4.2: the atlas of a.charts (chooseSeed's, when it made one).
void parametrizeStage(const Mesh& mesh, const BuildOptions& options, BuildArtifacts& a, Charted& c, BuildReport* report,
                      Progress& progress) {
  if (c.atlas) {
    a.atlas = std::move(*std::exchange(c.atlas, std::nullopt));
    return;
  }
  StageClock clock(report, progress, "parametrize");
  a.atlas = parametrize(mesh, a.charts, options.parametrize, progress, &c.maps);
}

// The finest image's pack options: options.pack with the walk started near `last_scale` and, unless
// options.pack sets chart scales itself, the charts around small holes enlarged (smallHoleChartScale).
PackOptions finestPackOptions(const Mesh& mesh, const BuildOptions& options, const BuildArtifacts& a,
                              double last_scale) {
  PackOptions po = options.pack;
  po.start_scale_hint = last_scale;
  if (po.chart_scale.empty())
    po.chart_scale = detail::smallHoleChartScale(mesh, a.topology, a.charts, a.atlas, po.budget);
  return po;
}

// §4.3–4.5 with every remedy (splits, far moves, the budget search).
detail::Recovery finestRecovery(const Mesh& mesh, const BuildOptions& options,
                                std::chrono::steady_clock::time_point build_start) {
  detail::Recovery r;
  r.restart = [&mesh, &options](const BuildArtifacts& a, double last_scale) {
    return finestPackOptions(mesh, options, a, last_scale);
  };
  r.max_splits = kMaxSplits;
  r.accept_far_moves = true;
  r.search_budget = true;
  r.build_start = build_start;
  return r;
}

// The figures of chartify, parametrize, pack, sample and zipper.
void reportStages(BuildReport& r, const BuildArtifacts& a, const ZipperedImage& z,
                  const detail::RecoveryReport& recovered, const ParamCache& maps) {
  r.chartify = measureCharts(a.charts);
  r.split_charts = recovered.split_charts;
  r.far_moves_accepted = recovered.far_moves_accepted;
  r.reused_maps = maps.hits;
  r.stretch_efficiency = a.atlas.stretch_efficiency;
  r.flipped_triangles = a.atlas.flipped_triangles;
  r.param_repairs = a.atlas.repairs;
  r.width = a.layout.width;
  r.height = a.layout.height;
  r.packing_efficiency = a.layout.packing_efficiency;
  r.walk_packing_efficiency = a.layout.walk_packing_efficiency;
  r.grown_charts = a.layout.grown_charts;
  r.packed_stretch_efficiency = a.layout.stretch_efficiency;
  r.cut_node_samples = z.cut_node_samples;
  r.unified_samples = z.unified_samples;
  const std::vector<double>& m = recovered.pack.chart_scale;
  r.enlarged_charts = detail::enlargedCharts(m);
  r.largest_chart_scale = m.empty() ? 1.0 : *std::max_element(m.begin(), m.end());
}

}  // namespace

namespace detail {

SurfaceClosing closeHoles(const Mesh& mesh, const BuildOptions& options, Progress& progress) {
  SurfaceClosing c;
  if (mesh.faces.empty() || !(options.close_holes.min_samples > 0)) return c;
  const auto start = std::chrono::steady_clock::now();
  c.ran = true;
  progress.stage("close holes");
  progress.update(0);
  c.closed = closeSmallHoles(mesh, buildTopology(mesh), options.pack.budget, options.close_holes);
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return c;
}

void recordClosedHoles(BuildReport* report, const SurfaceClosing& c) {
  if (!report) return;
  report->closed_holes = c.closed.holes;
  report->closed_hole_faces = c.closed.faces_added;
  report->small_loops_kept = c.closed.kept_small;
  if (c.ran) report->times.insert(report->times.begin(), StageTime{"close holes", c.seconds});
}

void markClosedHoles(GeometryImage& image, size_t holes) {
  if (holes > 0) image.attributes[kClosedHolesAttribute] = std::to_string(holes);
}

GeometryImage finishImage(ZipperedImage zippered, const Mesh& mesh, const BuildArtifacts& a,
                          const BuildOptions& built) {
  GeometryImage image = std::move(zippered.image);
  image.chart_count = uint32_t(a.charts.charts.size());
  image.source = mesh.source;
  BuildOptions header = built;
  header.seed_tries = 1;
  image.attributes["options"] = describeOptions(header);
  return image;
}

Result<GeometryImage> buildFinest(const Mesh& mesh, const BuildOptions& options, Progress& progress,
                                  BuildReport* report, BuildArtifacts& a, RecoveryReport& recovered) {
  if (mesh.faces.empty()) return makeError(ErrorCode::BadInput, mesh.source + ": the mesh has no faces");
  const auto build_start = std::chrono::steady_clock::now();
  Charted charted = chartifyStage(mesh, options, a, report, progress);  // §4.1
  parametrizeStage(mesh, options, a, charted, report, progress);        // §4.2
  BuildOptions run = options;
  run.chartify.seed = charted.seed;  // splits regrow charts with the seed chosen
  auto zippered = packSampleZipper(mesh, run, finestRecovery(mesh, run, build_start), a, charted.maps, recovered,
                                   report, progress, std::move(charted.layout));  // §4.3–4.5
  if (!zippered) return zippered.error();
  if (report) reportStages(*report, a, *zippered, recovered, charted.maps);
  if (options.optimize_enabled) {  // §4.6
    StageClock clock(report, progress, "optimize");
    zippered = optimize(mesh, *zippered, options.optimize, report ? &report->optimize : nullptr, progress);
  }
  GeometryImage image = finishImage(std::move(*zippered), mesh, a, run);
  if (report) report->reconstruction = measureReconstruction(image);
  return image;
}

}  // namespace detail

Result<GeometryImage> build(const Mesh& mesh, const BuildOptions& options, Progress& progress, BuildReport* report,
                            BuildArtifacts* artifacts) {
  if (options.auto_charts) {  // buildLevels searches the count and keeps the chosen count's level 0
    BuildOptions one = options;
    one.levels = 1;
    auto levels = buildLevels(mesh, one, progress, report, artifacts);
    if (!levels) return levels.error();
    return std::move(levels->front());
  }
  BuildArtifacts local;
  BuildArtifacts& a = artifacts ? *artifacts : local;
  detail::SurfaceClosing closing = detail::closeHoles(mesh, options, progress);
  detail::recordClosedHoles(report, closing);
  const size_t holes = closing.closed.holes;
  if (holes > 0) a.closed_mesh = std::move(closing.closed.mesh);
  detail::RecoveryReport recovered;
  auto image = detail::buildFinest(a.closed_mesh ? *a.closed_mesh : mesh, options, progress, report, a, recovered);
  if (image) detail::markClosedHoles(*image, holes);
  return image;
}

Result<BuildArtifacts> buildUntil(const Mesh& input, const BuildOptions& options, Stage last, Progress& progress,
                                  BuildReport* report) {
  if (input.faces.empty()) return makeError(ErrorCode::BadInput, input.source + ": the mesh has no faces");
  BuildArtifacts a;
  detail::SurfaceClosing closing = detail::closeHoles(input, options, progress);
  detail::recordClosedHoles(report, closing);
  if (closing.closed.holes > 0) a.closed_mesh = std::move(closing.closed.mesh);
  const Mesh& mesh = a.closed_mesh ? *a.closed_mesh : input;
  Charted charted = chartifyStage(mesh, options, a, report, progress);
  if (last == Stage::Chartify) return a;
  parametrizeStage(mesh, options, a, charted, report, progress);
  if (report) report->stretch_efficiency = a.atlas.stretch_efficiency;
  if (last == Stage::Parametrize) return a;
  const PackOptions po = finestPackOptions(mesh, options, a, 0);
  if (charted.layout && po.chart_scale.empty()) {
    a.layout = std::move(*charted.layout);
    return a;
  }
  StageClock clock(report, progress, "pack");
  auto packed = pack(mesh, a.charts, a.atlas, po, progress);
  if (!packed) return packed.error();
  a.layout = std::move(*packed);
  return a;
}

}  // namespace mcgim
