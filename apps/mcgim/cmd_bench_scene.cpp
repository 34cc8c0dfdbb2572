// mcgim bench scene: a grid of instances of one MCGIM (or mesh, built first) drawn from inside the grid (most
// instances behind or beside the camera), from outside (every instance on screen) and from above looking up
// (none on screen: the frame's fixed cost), each with GPU culling
// on and off in the same run: tiles, triangles and draws submitted, the median frame time, the ratio, and
// whether the culled image equals the unculled one.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "cli.h"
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

// The rows of one view: culled ("on", and "occl" with occlusion), unculled ("off"); with both, each culled one's
// ratio to the unculled frame time and its pixels that differ from the unculled image.
void printView(const char* name, const std::vector<std::pair<const char*, ViewFigures>>& rows) {
  for (const auto& [cull, f] : rows)
    std::printf("%-8s %-4s %9zu %9zu %11zu %11zu %7zu %9.2f\n", name, cull, f.stats.tiles_drawn, f.stats.tiles,
                f.stats.triangles_drawn, f.stats.triangles, f.stats.draws, f.median_ms);
  if (rows.size() < 2 || rows.back().first != std::string("off")) return;
  const ViewFigures& off = rows.back().second;
  for (size_t k = 0; k + 1 < rows.size(); ++k) {
    const ViewFigures& on = rows[k].second;
    const ImageDiff d = diffImages(on.image, off.image, 0);
    std::printf("%-8s %s: unculled / culled frame time %.2fx; images %s (%zu pixels differ)\n", name, rows[k].first,
                on.median_ms > 0 ? off.median_ms / on.median_ms : 0.0, d.differing == 0 ? "identical" : "DIFFER",
                d.differing);
  }
}

int runSceneBench(const SceneBenchArgs& a) {
  int width = 0, height = 0;
  char x = 0, extra = 0;
  if (std::sscanf(a.size.c_str(), "%d%c%d%c", &width, &x, &height, &extra) != 3 || x != 'x' || width < 1 || height < 1)
    return fail(makeError(ErrorCode::BadUsage, "--size " + a.size + ": expected WIDTHxHEIGHT, e.g. 1280x720"));
  UpAxis up = UpAxis::PosY;
  if (!a.up.empty()) {
    auto parsed = parseUpOption(a.up);
    if (!parsed) return fail(parsed.error());
    up = *parsed;
  } else if (isMcgimPath(a.input)) {
    if (auto first = readMcgim(a.input)) up = recordedUp(*first);
  }
  SceneViewOptions view;
  view.viewport_height = height;
  view.pixel_error = a.pixel_error;
  view.fov_y = 60 * 3.14159265358979323846 / 180;
  if (a.lod == "auto") {
    view.level = kAutoLevel;
  } else if (std::sscanf(a.lod.c_str(), "%d%c", &view.level, &extra) != 1 || view.level < 0) {
    return fail(makeError(ErrorCode::BadUsage, "--lod " + a.lod + ": expected auto or a level number"));
  }
  BuildOptions build = a.build;
  build.levels = view.level == 0 ? 1 : 0;
  ConsoleProgress progress;
  auto input = loadSceneInput(a.input, a.grid, up, build, progress, stdout);
  if (!input) return fail(input.error());
  DeviceOptions device_options;
  device_options.name = a.device;
  auto engine = createEngine(device_options);
  if (!engine) return fail(engine.error());
  auto renderer = createSceneRenderer(**engine);
  if (!renderer) return fail(renderer.error());
  auto scene =
      uploadScene(*(*engine)->device, *(*engine)->expand, *(*renderer)->cull, input->sources, input->instances);
  if (!scene) return fail(scene.error());
  if (auto s = bindScenePipelines(*(*engine)->device, *(*renderer)->pipelines, **scene); !s) return fail(s.error());
  auto target = createRenderTarget(*(*engine)->device, uint32_t(width), uint32_t(height));
  if (!target) return fail(target.error());
  const double aspect = double(width) / height;
  std::printf("scene: %zu instances of %s at %dx%d on %s, %d frames per row (median)\n", input->instances.size(),
              a.input.c_str(), width, height, (*engine)->device->name().c_str(), a.frames);
  std::printf("%-8s %-4s %9s %9s %11s %11s %7s %9s\n", "view", "cull", "tiles", "of", "triangles", "of", "draws",
              "frame ms");
  CameraOptions outside_options;
  outside_options.up = up;
  const Camera inside = insideCamera(**scene, up, aspect);
  const Vec3 eye{inside.eye.x, inside.eye.y, inside.eye.z};
  const Vec3 behind = eye + upVector(up) * (*scene)->bounds.diagonal();
  const std::pair<const char*, Camera> cameras[3] = {
      {"inside", inside},
      {"outside", frameBox((*scene)->bounds, aspect, outside_options)},
      {"above",
       lookAtCamera(behind, behind + upVector(up), upVector(up) == Vec3{1, 0, 0} ? Vec3{0, 1, 0} : Vec3{1, 0, 0}, 60,
                    aspect, (*scene)->bounds)}};
  const uint32_t flags = view.cull_flags;
  for (const auto& [name, camera] : cameras) {
    std::vector<std::pair<const char*, ViewFigures>> rows;
    for (const char* cull : {"on", "occl", "off"}) {
      if (cull == std::string("occl") && !a.occlusion) continue;
      if (a.cull != "both" && (a.cull == "off") != (cull == std::string("off"))) continue;
      view.cull = cull != std::string("off");
      view.cull_flags = cull == std::string("occl") ? flags | gpu::kCullOcclusion : flags;
      auto f = timeFrames(**engine, **renderer, **scene, **target, camera, view, a.frames);
      if (!f) return fail(f.error());
      rows.emplace_back(cull, std::move(*f));
    }
    printView(name, rows);
  }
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
  addBuildOptions(*cmd, a->build);
  cmd->callback([&handler, a] { handler = [a] { return runSceneBench(*a); }; });
}

}  // namespace mcgim::cli
