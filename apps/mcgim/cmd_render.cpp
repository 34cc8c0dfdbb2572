// mcgim render IN -o OUT.png: the MCGIM (or a mesh, built first) expanded on the GPU (§3) and drawn offscreen.
#include <cstdio>

#include "cli.h"
#include "mcgim_file.h"
#include "png.h"
#include "reconstruct.h"
#include "renderer.h"
#include "scene_input.h"
#include "texture.h"

namespace mcgim::cli {

Result<std::pair<double, double>> parseView(const std::string& s) {
  double yaw = 0, pitch = 0;
  char comma = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%lf%c%lf%c", &yaw, &comma, &pitch, &extra) != 3 || comma != ',')
    return makeError(ErrorCode::BadUsage, "--view " + s + ": expected YAW,PITCH in degrees, e.g. 30,20");
  return std::pair{yaw, pitch};
}

namespace {

Result<std::pair<int, int>> parseSize(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    return makeError(ErrorCode::BadUsage, "--size " + s + ": expected WIDTHxHEIGHT, e.g. 1024x768");
  return std::pair{w, h};
}

Result<int> parseLod(const std::string& s) {
  if (s == "auto") return kAutoLevel;
  int level = -1;
  char extra = 0;
  if (std::sscanf(s.c_str(), "%d%c", &level, &extra) != 1 || level < 0)
    return makeError(ErrorCode::BadUsage, "--lod " + s + ": expected auto or a level number (0: the finest)");
  return level;
}

int renderAndWrite(const GeometryImage& image, const std::string& output, const RenderOptions& options) {
  auto rendered = renderOffscreen(image, options);
  if (!rendered) return fail(rendered.error());
  if (auto s = writePng(*rendered, output); !s) return fail(s.error());
  std::printf("rendered %dx%d %s on %s: %s\n", rendered->width, rendered->height, renderModeName(options.mode),
              rendered->device.c_str(), output.c_str());
  return 0;
}

// The options of `mcgim render`.
struct RenderArgs {
  std::string input, output, size = "1024x768", mode = "shaded", view, texture, filter = "anisotropic", lod = "0";
  std::string up;    // empty: the MCGIM's recorded up axis, else +y
  std::string grid;  // COLUMNSxROWS instances of IN
  std::string cull = "on";
  bool occlusion = false;
  double pixel_error = 1;
  bool normal_map = false;
  double fov = 40, zoom = 1;
  int supersample = 1;
  std::string device;
  bool validation = false;
  BuildOptions build;
};

// Declares the options of `mcgim render` on `cmd`, bound to `a`.
void addRenderOptions(CLI::App& cmd, RenderArgs& a) {
  cmd.add_option("IN", a.input, "MCGIM (.exr or .mcz), mesh, or scene file (.json)")->required();
  cmd.add_option("-o,--output", a.output, "output PNG")->required();
  cmd.add_option("--size", a.size, "image size WIDTHxHEIGHT")->capture_default_str();
  cmd.add_option("--mode", a.mode,
                 "shaded | charts | normals | wireframe | seams | texture | texture-unlit (normal-map: --normal-map)")
      ->capture_default_str();
  cmd.add_option("--texture", a.texture, "the MCGIM's k× texture (mcgim texture) for the texture modes");
  cmd.add_option(
         "--filter", a.filter,
         "texture filter: anisotropic (up to 16 trilinear taps along the pixel's footprint) | trilinear | nearest")
      ->capture_default_str();
  cmd.add_option("--supersample", a.supersample,
                 "antialiasing: N×N samples a pixel, each drawn and texture-filtered at its own position, averaged")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSupersample));
  cmd.add_option("--view", a.view, "camera yaw,pitch in degrees (default 30,20)");
  cmd.add_option("--up", a.up,
                 "the model's up axis: +x -x +y -y +z -z (default: the one `build --up` recorded, else +y)");
  cmd.add_option("--fov", a.fov, "vertical field of view in degrees")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 170.0));
  cmd.add_option("--zoom", a.zoom, "magnification towards the bounding box centre (1 frames the whole model)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1000.0));
  cmd.add_option("--lod", a.lod,
                 "level of detail: a level number (0: the finest) or auto, the coarsest whose error projects to at "
                 "most --pixel-error pixels")
      ->capture_default_str();
  cmd.add_option("--pixel-error", a.pixel_error, "--lod auto: the largest projected error, in pixels")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd.add_flag("--normal-map", a.normal_map,
               "shade with the normal maps beside the MCGIM (mcgim build --normal-map: STEM.normals<level>.png)");
  cmd.add_option("--grid", a.grid, "draw COLUMNSxROWS instances of IN (e.g. 10x10), as a scene");
  cmd.add_option("--cull", a.cull, "scenes: GPU culling of grid tiles outside the view or facing away, on | off")
      ->capture_default_str()
      ->check(CLI::IsMember({"on", "off"}));
  cmd.add_flag("--occlusion", a.occlusion,
               "scenes: also cull tiles hidden behind the depth of a first frame drawn from the same view");
  cmd.add_option("--device", a.device,
                 "Vulkan device name substring (default: $MCGIM_DEVICE, else discrete > integrated > CPU)");
  cmd.add_flag("--validation", a.validation, "enable the Vulkan validation layers");
  addBuildOptions(cmd, a.build);
}

// The RenderOptions of the flags (no textures yet); BadUsage for a malformed --size, --mode, --filter, --view,
// --up or --lod, checked in that order.
Result<RenderOptions> renderOptionsOf(const RenderArgs& a) {
  RenderOptions options;
  auto size = parseSize(a.size);
  if (!size) return size.error();
  options.width = size->first;
  options.height = size->second;
  auto mode = parseRenderMode(a.mode);
  if (!mode) return mode.error();
  options.mode = *mode;
  auto filter = parseTextureFilter(a.filter);
  if (!filter) return filter.error();
  options.texture_filter = *filter;
  options.supersample = a.supersample;
  if (!a.view.empty()) {
    auto view = parseView(a.view);
    if (!view) return view.error();
    options.camera.yaw_deg = view->first;
    options.camera.pitch_deg = view->second;
  }
  if (!a.up.empty()) {
    auto up = parseUpOption(a.up);
    if (!up) return up.error();
    options.camera.up = *up;
  }
  options.camera.fov_deg = a.fov;
  options.camera.margin /= a.zoom;
  options.device = a.device;
  options.validation = a.validation;
  auto lod = parseLod(a.lod);
  if (!lod) return lod.error();
  options.level = *lod;
  options.pixel_error = a.pixel_error;
  return options;
}

// The mip chain of the k× texture PNG at `path` for `image` (its size checked by textureScaleFor).
Result<std::vector<RgbaImage>> textureMips(const std::string& path, const GeometryImage& image) {
  auto png = readImage(path);
  if (!png) return png.error();
  if (auto k = textureScaleFor(image, *png, path); !k) return k.error();
  return mcgimMipChain(*png);
}

// The mip chain of each level's normal map beside the MCGIM `input` (STEM.normals<level>.png); BadUsage when
// `input` is a mesh, BadInput when a level's map is missing.
Result<std::vector<std::vector<RgbaImage>>> normalMapMips(const std::string& input,
                                                          const std::vector<GeometryImage>& levels) {
  if (!isMcgimPath(input))
    return makeError(ErrorCode::BadUsage, input + ": --normal-map needs an MCGIM built with --normal-map");
  std::vector<std::vector<RgbaImage>> maps;
  for (size_t k = 0; k < levels.size(); ++k) {
    const std::string path = normalMapPath(input, k);
    auto png = readImage(path);
    if (!png)
      return makeError(ErrorCode::BadInput,
                       path + ": no normal map for level " + std::to_string(k) + " (mcgim build --normal-map K)");
    if (auto k_ok = textureScaleFor(levels[k], *png, path); !k_ok) return k_ok.error();
    maps.push_back(mcgimMipChain(*png));
  }
  return maps;
}

// `mcgim render SCENE.json` or `IN --grid NxM`: every instance at the level --lod selects, culled on the GPU
// unless --cull off; prints the tiles and triangles drawn.
int runRenderScene(const RenderArgs& a, const RenderOptions& options) {
  if (texturedMode(options.mode) || a.normal_map || !a.texture.empty())
    return fail(
        makeError(ErrorCode::BadUsage, "scenes are drawn in the modes shaded, charts, normals, wireframe, seams"));
  ConsoleProgress progress;
  BuildOptions build = a.build;
  build.levels = options.level == 0 ? 1 : 0;
  UpAxis up = options.camera.up;
  if (a.up.empty() && isMcgimPath(a.input))
    if (auto first = readMcgim(a.input)) up = recordedUp(*first);
  auto input = loadSceneInput(a.input, a.grid, up, build, progress, stdout);
  if (!input) return fail(input.error());
  DeviceOptions device_options;
  device_options.name = options.device;
  device_options.validation = options.validation;
  auto engine = createEngine(device_options);
  if (!engine) return fail(engine.error());
  auto target = createRenderTarget(*(*engine)->device, uint32_t(options.width), uint32_t(options.height),
                                   uint32_t(options.supersample));
  if (!target) return fail(target.error());
  auto renderer = createSceneRenderer(**engine);
  if (!renderer) return fail(renderer.error());
  auto scene =
      uploadScene(*(*engine)->device, *(*engine)->expand, *(*renderer)->cull, input->sources, input->instances);
  if (!scene) return fail(scene.error());
  CameraOptions camera_options = options.camera;
  camera_options.up = up;
  const Camera camera = sceneCamera(input->scene, **scene, double(options.width) / options.height, camera_options);
  SceneViewOptions view;
  view.cull = a.cull == "on";
  view.level = options.level;
  view.pixel_error = options.pixel_error;
  view.fov_y =
      (input->scene.camera ? input->scene.camera->fov_deg : options.camera.fov_deg) * 3.14159265358979323846 / 180;
  view.viewport_height = options.height;
  SceneStats stats;
  if (a.occlusion) {
    view.cull_flags |= gpu::kCullOcclusion;
    Status first = submitSceneFrame(**engine, **renderer, **scene, **target, camera, options.mode, view);
    if (!first) return fail(first.error());
  }
  auto rendered = renderSceneFrame(**engine, **renderer, **scene, **target, camera, options.mode, view, &stats);
  if (!rendered) return fail(rendered.error());
  if (auto s = writePng(*rendered, a.output); !s) return fail(s.error());
  std::printf("rendered %dx%d %s on %s: %s\n", rendered->width, rendered->height, renderModeName(options.mode),
              rendered->device.c_str(), a.output.c_str());
  std::printf("scene              %zu instances of %zu sources, culling %s%s\n", stats.instances, input->sources.size(),
              a.cull.c_str(), a.occlusion && view.cull ? " with occlusion" : "");
  std::printf("tiles drawn        %zu of %zu (%zu draws)\ntriangles drawn    %zu of %zu\n", stats.tiles_drawn,
              stats.tiles, stats.draws, stats.triangles_drawn, stats.triangles);
  return 0;
}

// `mcgim render`: loads (or builds) the levels, draws the one --lod selects with the textures asked for, writes
// the PNG and prints what was drawn; an exit code.
int runRender(const RenderArgs& a) {
  if (auto s = checkOutputPath(a.output, {a.input}); !s) return fail(s.error());
  auto parsed = renderOptionsOf(a);
  if (!parsed) return fail(parsed.error());
  RenderOptions options = *parsed;
  if (isSceneInput(a.input, a.grid)) return runRenderScene(a, options);
  ConsoleProgress progress;
  BuildOptions build = a.build;
  build.levels = options.level == 0 ? 1 : 0;  // a mesh is built as a chain where a coarser level may be drawn
  auto levels = loadOrBuildLevels(a.input, build, progress);
  if (!levels) return fail(levels.error());
  if (a.up.empty()) options.camera.up = recordedUp(levels->front());
  std::vector<RgbaImage> mips;
  if (!a.texture.empty()) {
    auto texture = textureMips(a.texture, levels->front());
    if (!texture) return fail(texture.error());
    mips = std::move(*texture);
    options.texture = &mips;
  }
  std::vector<std::vector<RgbaImage>> maps;
  if (a.normal_map) {
    auto normal_maps = normalMapMips(a.input, *levels);
    if (!normal_maps) return fail(normal_maps.error());
    maps = std::move(*normal_maps);
    options.mode = RenderMode::NormalMap;
    options.level_textures = &maps;
  }
  size_t drawn = 0;
  auto rendered = renderOffscreenLevels(*levels, options, &drawn);
  if (!rendered) return fail(rendered.error());
  if (auto s = writePng(*rendered, a.output); !s) return fail(s.error());
  char how[96] = "";
  if (options.level == kAutoLevel)
    std::snprintf(how, sizeof(how), ", the coarsest within %g pixel%s", a.pixel_error, a.pixel_error == 1 ? "" : "s");
  std::printf("rendered %dx%d %s on %s: %s\nlevel              %zu of %zu (%zu triangles)%s\n", rendered->width,
              rendered->height, renderModeName(options.mode), rendered->device.c_str(), a.output.c_str(), drawn,
              levels->size(), measureReconstruction((*levels)[drawn]).triangles, how);
  return 0;
}

}  // namespace

int renderToPng(const GeometryImage& image, const std::string& output, const std::string& mode,
                const CameraOptions& camera) {
  RenderOptions options;
  options.camera = camera;
  auto m = parseRenderMode(mode);
  if (!m) return fail(m.error());
  options.mode = *m;
  return renderAndWrite(image, output, options);
}

void addRender(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("render", "render an MCGIM (or a mesh, built first) to a PNG, headless");
  auto a = std::make_shared<RenderArgs>();
  addRenderOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runRender(*a); }; });
}

}  // namespace mcgim::cli
