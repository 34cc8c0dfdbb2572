// mcgim bench scene: a grid of instances of one MCGIM (or mesh, built first) drawn from inside the grid (most
// instances behind or beside the camera), from outside (every instance on screen) and from above looking up
// (none on screen: the frame's fixed cost), each with GPU culling
// on and off in the same run: tiles, triangles and draws submitted, the median frame time, the ratio, and
// whether the culled image equals the unculled one. With --json, one JSON object instead of the text.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cli.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "scene_input.h"

namespace mcgim::cli {

namespace {

struct SceneBenchArgs {
  std::string input = "assets/horse.ply", grid = "10x10", size = "1280x720", up, lod = "0";
  int frames = 9;
  double pixel_error = 1;
  bool occlusion = false;
  std::string cull = "both";  // the rows timed: culled, unculled, or both (with their ratios)
  std::string device;
  BuildOptions build;
  bool json = false;  // one JSON object on stdout instead of the text, no progress
};

struct ViewFigures {
  SceneStats stats;
  double median_ms = 0;
  RenderedImage image;
};

// The eye in the middle of the grid at the instances' mid height, looking along the columns turned 20° towards
// the rows: most instances are behind or beside it.
Camera insideCamera(const GpuScene& scene, UpAxis up, double aspect) {
  const Box3& bounds = scene.bounds;
  const Vec3 u = upVector(up);
  const Vec3 columns = std::abs(u.x) > 0 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  const Vec3 rows = cross(u, columns);
  const Vec3 eye = bounds.center();
  const double turn = 20 * 3.14159265358979323846 / 180;
  const Vec3 look = columns * std::cos(turn) + rows * std::sin(turn);
  return lookAtCamera(eye, eye + look, u, 60, aspect, bounds, nearestInstanceDistance(scene, eye));
}

// `frames` timed frames of `scene` (plan, cull, draw, wait), after one untimed; the last frame's image.
Result<ViewFigures> timeFrames(Engine& engine, SceneRenderer& renderer, GpuScene& scene, RenderTarget& target,
                               const Camera& camera, const SceneViewOptions& view, int frames) {
  ViewFigures f;
  std::vector<double> ms;
  for (int k = 0; k <= frames; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    Status st = submitSceneFrame(engine, renderer, scene, target, camera, RenderMode::Shaded, view, &f.stats);
    if (!st) return st.error();
    if (k > 0) ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  f.median_ms = ms.empty() ? 0 : ms[ms.size() / 2];
  auto image = readRenderTarget(*engine.device, target);
  if (!image) return image.error();
  f.image = std::move(*image);
  return f;
}

// One row of the table: a view timed with one culling mode.
struct SceneRow {
  std::string view, cull;  // cull: "on", "occl" or "off"
  SceneStats stats;
  double median_ms = 0;
};

// A culled row of a view against the view's unculled row.
struct CullComparison {
  std::string view, cull;
  double unculled_per_culled = 0;  // frame times; 0 when the culled frame took no time
  size_t differing_pixels = 0;     // of the culled image against the unculled one
};

// Every row and comparison, in the order of the text.
struct SceneBenchRun {
  std::vector<SceneRow> rows;
  std::vector<CullComparison> comparisons;
};

// One line of the table.
void printSceneRow(const SceneRow& r) {
  std::printf("%-8s %-4s %9zu %9zu %11zu %11zu %7zu %9.2f\n", r.view.c_str(), r.cull.c_str(), r.stats.tiles_drawn,
              r.stats.tiles, r.stats.triangles_drawn, r.stats.triangles, r.stats.draws, r.median_ms);
}

// One comparison line, below its view's rows.
void printComparison(const CullComparison& c) {
  std::printf("%-8s %s: unculled / culled frame time %.2fx; images %s (%zu pixels differ)\n", c.view.c_str(),
              c.cull.c_str(), c.unculled_per_culled, c.differing_pixels == 0 ? "identical" : "DIFFER",
              c.differing_pixels);
}

// The rows of one view (culled "on", and "occl" with occlusion, unculled "off") appended to `run`, and, when the
// unculled row was timed after a culled one, each culled row's comparison with it; printed unless `quiet`.
void addView(const char* name, const std::vector<std::pair<const char*, ViewFigures>>& timed, SceneBenchRun& run,
             bool quiet) {
  for (const auto& [cull, f] : timed) {
    run.rows.push_back({name, cull, f.stats, f.median_ms});
    if (!quiet) printSceneRow(run.rows.back());
  }
  if (timed.size() < 2 || timed.back().first != std::string("off")) return;
  const ViewFigures& off = timed.back().second;
  for (size_t k = 0; k + 1 < timed.size(); ++k) {
    const ViewFigures& on = timed[k].second;
    const ImageDiff d = diffImages(on.image, off.image, 0);
    run.comparisons.push_back(
        {name, timed[k].first, on.median_ms > 0 ? off.median_ms / on.median_ms : 0.0, d.differing});
    if (!quiet) printComparison(run.comparisons.back());
  }
}

// The frame size, up axis and view options `a` asks for; BadUsage naming a malformed option.
struct SceneBenchSettings {
  int width = 0, height = 0;
  UpAxis up = UpAxis::PosY;
  SceneViewOptions view;
};
Result<SceneBenchSettings> sceneBenchSettings(const SceneBenchArgs& a) {
  SceneBenchSettings s;
  char x = 0, extra = 0;
  if (std::sscanf(a.size.c_str(), "%d%c%d%c", &s.width, &x, &s.height, &extra) != 3 || x != 'x' || s.width < 1 ||
      s.height < 1)
    return makeError(ErrorCode::BadUsage, "--size " + a.size + ": expected WIDTHxHEIGHT, e.g. 1280x720");
  if (!a.up.empty()) {
    auto parsed = parseUpOption(a.up);
    if (!parsed) return parsed.error();
    s.up = *parsed;
  } else if (isMcgimPath(a.input)) {
    if (auto first = readMcgim(a.input)) s.up = recordedUp(*first);
  }
  s.view.viewport_height = s.height;
  s.view.pixel_error = a.pixel_error;
  s.view.fov_y = 60 * 3.14159265358979323846 / 180;
  if (a.lod == "auto") {
    s.view.level = kAutoLevel;
  } else if (std::sscanf(a.lod.c_str(), "%d%c", &s.view.level, &extra) != 1 || s.view.level < 0) {
    return makeError(ErrorCode::BadUsage, "--lod " + a.lod + ": expected auto or a level number");
  }
  return s;
}

// The scene on the GPU, with what draws it (members in the order they are made, so destroyed in reverse).
struct SceneBenchGpu {
  std::unique_ptr<Engine> engine;
  std::unique_ptr<SceneRenderer> renderer;
  std::unique_ptr<GpuScene> scene;
  std::unique_ptr<RenderTarget> target;
};
Result<SceneBenchGpu> sceneBenchGpu(const SceneBenchArgs& a, const SceneInput& input, const SceneBenchSettings& s) {
  SceneBenchGpu g;
  DeviceOptions device_options;
  device_options.name = a.device;
  auto engine = createEngine(device_options);
  if (!engine) return engine.error();
  g.engine = std::move(*engine);
  auto renderer = createSceneRenderer(*g.engine);
  if (!renderer) return renderer.error();
  g.renderer = std::move(*renderer);
  auto scene = uploadScene(*g.engine->device, *g.engine->expand, *g.renderer->cull, input.sources, input.instances);
  if (!scene) return scene.error();
  g.scene = std::move(*scene);
  if (auto st = bindScenePipelines(*g.engine->device, *g.renderer->pipelines, *g.scene); !st) return st.error();
  auto target = createRenderTarget(*g.engine->device, uint32_t(s.width), uint32_t(s.height));
  if (!target) return target.error();
  g.target = std::move(*target);
  return g;
}

// The rows and comparisons of the three views (inside, outside, above), each timed with the culling modes --cull and
// --occlusion ask for.
Result<SceneBenchRun> benchViews(SceneBenchGpu& g, const SceneBenchArgs& a, SceneBenchSettings s) {
  const double aspect = double(s.width) / s.height;
  CameraOptions outside_options;
  outside_options.up = s.up;
  const Camera inside = insideCamera(*g.scene, s.up, aspect);
  const Vec3 eye{inside.eye.x, inside.eye.y, inside.eye.z};
  const Vec3 up = upVector(s.up);
  const Vec3 behind = eye + up * g.scene->bounds.diagonal();
  const std::pair<const char*, Camera> cameras[3] = {
      {"inside", inside},
      {"outside", frameBox(g.scene->bounds, aspect, outside_options)},
      {"above", lookAtCamera(behind, behind + up, up == Vec3{1, 0, 0} ? Vec3{0, 1, 0} : Vec3{1, 0, 0}, 60, aspect,
                             g.scene->bounds)}};
  const uint32_t flags = s.view.cull_flags;
  SceneBenchRun run;
  for (const auto& [name, camera] : cameras) {
    std::vector<std::pair<const char*, ViewFigures>> timed;
    for (const char* cull : {"on", "occl", "off"}) {
      if (cull == std::string("occl") && !a.occlusion) continue;
      if (a.cull != "both" && (a.cull == "off") != (cull == std::string("off"))) continue;
      s.view.cull = cull != std::string("off");
      s.view.cull_flags = cull == std::string("occl") ? flags | gpu::kCullOcclusion : flags;
      auto f = timeFrames(*g.engine, *g.renderer, *g.scene, *g.target, camera, s.view, a.frames);
      if (!f) return f.error();
      timed.emplace_back(cull, std::move(*f));
    }
    addView(name, timed, run, a.json);
  }
  return run;
}

// `mcgim bench scene --json`'s object: the settings, the scene, `rows` and `comparisons`.
nlohmann::json sceneBenchJson(const SceneBenchArgs& a, const SceneBenchSettings& s, size_t instances,
                              const std::string& device, const SceneBenchRun& run) {
  nlohmann::json rows = nlohmann::json::array(), comparisons = nlohmann::json::array();
  for (const SceneRow& r : run.rows)
    rows.push_back({{"view", r.view},
                    {"cull", r.cull},
                    {"tiles_drawn", r.stats.tiles_drawn},
                    {"tiles", r.stats.tiles},
                    {"triangles_drawn", r.stats.triangles_drawn},
                    {"triangles", r.stats.triangles},
                    {"draws", r.stats.draws},
                    {"frame_ms", r.median_ms}});
  for (const CullComparison& c : run.comparisons)
    comparisons.push_back(
        {{"view", c.view},
         {"cull", c.cull},
         {"unculled_per_culled", c.unculled_per_culled > 0 ? nlohmann::json(c.unculled_per_culled) : nlohmann::json()},
         {"identical", c.differing_pixels == 0},
         {"differing_pixels", c.differing_pixels}});
  return {{"input", a.input},
          {"grid", a.grid},
          {"instances", instances},
          {"width", s.width},
          {"height", s.height},
          {"device", device},
          {"frames", a.frames},
          {"up", upAxisName(s.up)},
          {"lod", s.view.level == kAutoLevel ? nlohmann::json("auto") : nlohmann::json(s.view.level)},
          {"pixel_error", a.pixel_error},
          {"cull", a.cull},
          {"occlusion", a.occlusion},
          {"rows", rows},
          {"comparisons", comparisons}};
}

// `mcgim bench scene`: the table (or, with --json, its JSON object); an exit code.
int runSceneBench(const SceneBenchArgs& a) {
  auto settings = sceneBenchSettings(a);
  if (!settings) return fail(settings.error());
  const SceneBenchSettings& s = *settings;
  BuildOptions build = a.build;
  build.levels = s.view.level == 0 ? 1 : 0;
  ConsoleProgress progress(a.json);
  auto input = loadSceneInput(a.input, a.grid, s.up, build, progress, a.json ? stderr : stdout);
  if (!input) return fail(input.error());
  auto gpu = sceneBenchGpu(a, *input, s);
  if (!gpu) return fail(gpu.error());
  const std::string device = gpu->engine->device->name();
  if (!a.json) {
    std::printf("scene: %zu instances of %s at %dx%d on %s, %d frames per row (median)\n", input->instances.size(),
                a.input.c_str(), s.width, s.height, device.c_str(), a.frames);
    std::printf("%-8s %-4s %9s %9s %11s %11s %7s %9s\n", "view", "cull", "tiles", "of", "triangles", "of", "draws",
                "frame ms");
  }
  auto run = benchViews(*gpu, a, s);
  if (!run) return fail(run.error());
  if (a.json) printJson(sceneBenchJson(a, s, input->instances.size(), device, *run));
  return 0;
}

}  // namespace

void addSceneBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand(
      "scene", "a grid of instances from inside and outside, GPU culling on against off: tiles, triangles, frame time");
  auto a = std::make_shared<SceneBenchArgs>();
  cmd->add_option("IN", a->input, "MCGIM or mesh (built first)")->capture_default_str();
  cmd->add_option("--grid", a->grid, "COLUMNSxROWS instances")->capture_default_str();
  cmd->add_option("--size", a->size, "frame size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--frames", a->frames, "timed frames per row (the median is kept)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--up", a->up, "the model's up axis (default: the recorded one, else +y)");
  cmd->add_option("--lod", a->lod, "level of every instance, or auto (each its own, by --pixel-error)")
      ->capture_default_str();
  cmd->add_option("--pixel-error", a->pixel_error, "--lod auto: the largest projected error, in pixels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--cull", a->cull, "rows timed: on (culled), off (unculled) or both, with their ratios")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off", "both"}));
  cmd->add_flag("--occlusion", a->occlusion,
                "also time culling by occlusion against the frame before's depth (rows \"occl\")");
  cmd->add_option("--device", a->device, "Vulkan device name substring");
  cmd->add_flag("--json", a->json,
                "print one JSON object instead of the text, no progress (keys: README, JSON output)");
  addBuildOptions(*cmd, a->build);
  cmd->callback([&handler, a] { handler = [a] { return runSceneBench(*a); }; });
}

}  // namespace mcgim::cli
