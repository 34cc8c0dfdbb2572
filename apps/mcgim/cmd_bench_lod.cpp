// mcgim bench lod: every level of each mesh's chain (samples, triangles, geometry and normal PSNR against the
// source) beside meshoptimizer's simplifier at the level's triangle count, measured by the same metrics in the
// same run; the chain's build time against one level's; the frame time of a scene of many instances at
// several distances drawn with the level each one's projected error allows against level 0 everywhere. With
// --json, one JSON object instead of the text.
#include <meshoptimizer.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "cli.h"
#include "json_report.h"
#include "lod.h"
#include "reconstruct.h"
#include "renderer.h"
#include "texture.h"

namespace mcgim::cli {

namespace {

struct LevelRow {
  std::string mesh;
  size_t level = 0;
  int width = 0, height = 0;
  size_t defined = 0, triangles = 0;
  double geometry_psnr = 0, normal_psnr = 0;
  size_t simplified_triangles = 0;  // meshopt_simplify's, targeted at `triangles`
  double simplified_geometry_psnr = 0, simplified_normal_psnr = 0;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// meshopt_simplify of `mesh` to about `triangles` triangles (no error bound: the target decides).
Mesh simplified(const Mesh& mesh, size_t triangles) {
  std::vector<unsigned int> indices;
  for (const Face& f : mesh.faces) indices.insert(indices.end(), f.begin(), f.end());
  std::vector<float> positions;
  for (const Vec3& p : mesh.positions) positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
  std::vector<unsigned int> out(indices.size());
  const size_t n = meshopt_simplify(out.data(), indices.data(), indices.size(), positions.data(), mesh.positions.size(),
                                    3 * sizeof(float), std::min(indices.size(), 3 * triangles), 1.0f, 0, nullptr);
  Mesh s;
  s.positions = mesh.positions;
  for (size_t i = 0; i + 2 < n; i += 3) s.faces.push_back({out[i], out[i + 1], out[i + 2]});
  s.source = mesh.source + " (meshopt_simplify)";
  return s;
}

// Frame times of `instances` copies of the chain on a ground grid receding from the camera.
struct SceneFigures {
  double lod_ms = 0, finest_ms = 0;  // median frame
  size_t lod_triangles = 0, finest_triangles = 0;
  std::vector<size_t> instances_per_level;
  // How many times faster the LOD frame is than level 0 everywhere.
  double finestPerLod() const { return finest_ms / std::max(1e-9, lod_ms); }
};

double medianMs(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

Result<SceneFigures> benchScene(Engine& engine, const std::vector<GeometryImage>& levels, int side, int width,
                                int height, int frames, double pixel_error) {
  auto target = createRenderTarget(*engine.device, uint32_t(width), uint32_t(height));
  if (!target) return target.error();
  auto chain = uploadMcgimChain(*engine.device, *engine.expand, levels);
  if (!chain) return chain.error();
  if (Status s = expandChain(*engine.device, *engine.expand, **chain); !s) return s.error();
  const Box3& box = (*chain)->bounds;
  const double spacing = 1.5 * box.diagonal();
  // The grid spans x in ±(side − 1)/2 spacings and z from 0 to −(side − 1) spacings; the camera frames the
  // front row's middle instance and looks along −z, slightly down.
  CameraOptions co;
  co.yaw_deg = 0;
  co.pitch_deg = 15;
  const Camera base = frameBox(box, double(width) / double(height), co);
  const double fov_y = co.fov_deg * 3.14159265358979323846 / 180;
  std::vector<Vec3> offsets;
  for (int row = 0; row < side; ++row)
    for (int col = 0; col < side; ++col)
      offsets.push_back({(col - 0.5 * (side - 1)) * spacing, 0.0, -row * 1.0 * spacing});
  const Vec3 eye{base.eye.x, base.eye.y, base.eye.z};
  std::vector<size_t> chosen;
  SceneFigures f;
  f.instances_per_level.assign(levels.size(), 0);
  for (const Vec3& t : offsets) {
    Box3 moved;
    moved.add(box.lo + t);
    moved.add(box.hi + t);
    chosen.push_back(chooseLevel((*chain)->errors, distanceToBounds(eye, moved), fov_y, height, pixel_error));
    ++f.instances_per_level[chosen.back()];
  }
  // The far plane of the base camera covers one instance; the scene's reaches the last row.
  Camera scene = base;
  const double far_plane = length(eye - (box.center() + offsets.back())) + box.diagonal();
  scene.proj =
      glm::perspectiveRH_ZO(float(fov_y), float(width) / float(height), float(0.01 * box.diagonal()), float(far_plane));
  scene.proj[1][1] *= -1.0f;
  auto frame = [&](bool lod) -> Result<double> {
    const auto t0 = std::chrono::steady_clock::now();
    Status s = submitAndWait(*engine.device, [&](VkCommandBuffer cmd) {
      recordBeginRendering(cmd, **target);
      for (size_t i = 0; i < offsets.size(); ++i) {
        const glm::vec3 t(float(offsets[i].x), float(offsets[i].y), float(offsets[i].z));
        Camera c = scene;
        c.view = scene.view * glm::translate(glm::mat4(1.0f), t);
        c.view_proj = scene.proj * c.view;
        c.eye = scene.eye - t;
        const GpuMcgim& m = *(*chain)->levels[lod ? chosen[i] : 0];
        recordDraw(cmd, *engine.render, drawInput(m), RenderMode::Shaded, c, uint32_t(width), uint32_t(height));
      }
      recordEndRendering(cmd, **target);
    });
    if (!s) return s.error();
    return 1e3 * secondsSince(t0);
  };
  std::vector<double> lod_ms, finest_ms;
  for (int k = 0; k < frames + 1; ++k) {  // alternating, the first of each a warm-up
    auto a = frame(true);
    if (!a) return a.error();
    auto b = frame(false);
    if (!b) return b.error();
    if (k > 0) {
      lod_ms.push_back(*a);
      finest_ms.push_back(*b);
    }
  }
  f.lod_ms = medianMs(lod_ms);
  f.finest_ms = medianMs(finest_ms);
  std::vector<size_t> triangles;
  for (const GeometryImage& level : levels) triangles.push_back(measureReconstruction(level).triangles);
  for (size_t i = 0; i < offsets.size(); ++i) {
    f.lod_triangles += triangles[chosen[i]];
    f.finest_triangles += triangles[0];
  }
  return f;
}

// The level chosen at `size`×`size` for `pixel_error` in the default view, drawn shaded and with its normal map,
// each against the source mesh drawn with its own (area-weighted vertex) normals from the same camera.
struct NormalMapFigures {
  size_t level = 0;
  double plain_psnr = 0, mapped_psnr = 0;
};
Result<NormalMapFigures> benchNormalMap(Engine& engine, const Mesh& mesh, const std::vector<GeometryImage>& levels,
                                        int scale, int size, double pixel_error) {
  auto baked = bakeNormalMaps(levels, mesh, scale);
  if (!baked) return baked.error();
  std::vector<std::vector<RgbaImage>> maps;
  for (const RgbaImage& map : *baked) maps.push_back(mcgimMipChain(map));
  RenderOptions o;
  o.width = o.height = size;
  o.level = kAutoLevel;
  o.pixel_error = pixel_error;
  NormalMapFigures f;
  auto plain = renderMcgimLevels(engine, levels, o, &f.level);
  if (!plain) return plain.error();
  o.mode = RenderMode::NormalMap;
  o.level_textures = &maps;
  auto mapped = renderMcgimLevels(engine, levels, o);
  if (!mapped) return mapped.error();
  RenderOptions so;
  so.width = so.height = size;
  auto source = renderMesh(engine, mesh, definedBounds(levels[0]), so);  // framed as renderMcgimLevels frames
  if (!source) return source.error();
  f.plain_psnr = coveredPsnr(*plain, *source, kClearColor);
  f.mapped_psnr = coveredPsnr(*mapped, *source, kClearColor);
  return f;
}

// The options of `bench lod`.
struct LodArgs {
  std::vector<std::string> meshes{"assets/horse.ply", "assets/stanford-bunny.obj", "assets/fandisk.obj",
                                  "assets/spot.obj"};
  size_t samples = 1000000;
  int side = 8, frames = 15;
  std::string size = "1280x720", scene_mesh = "assets/horse.ply", csv = "bench-lod.csv";
  double pixel_error = 1;
  int normal_map = 2, image_size = 256;
  BuildOptions options;
  bool json = false;  // one JSON object on stdout instead of the text
};

// Declares the options of `bench lod` on `cmd`, bound to `a`.
void addLodOptions(CLI::App& cmd, LodArgs& a) {
  cmd.add_option("--meshes", a.meshes, "meshes")->capture_default_str()->delimiter(',');
  cmd.add_option("--samples", a.samples, "area-uniform samples per surface for each PSNR")->capture_default_str();
  cmd.add_option("--budget", a.options.pack.budget, "level 0's sample budget")->capture_default_str();
  cmd.add_option("--scene-mesh", a.scene_mesh, "the scene's mesh (one of --meshes)")->capture_default_str();
  cmd.add_option("--scene-side", a.side, "the scene is side × side instances")->capture_default_str();
  cmd.add_option("--frames", a.frames, "frames timed per mode (the median is kept)")->capture_default_str();
  cmd.add_option("--pixel-error", a.pixel_error, "the scene's LOD pixel error")->capture_default_str();
  cmd.add_option("--size", a.size, "the scene's frame size WIDTHxHEIGHT")->capture_default_str();
  cmd.add_option("--csv", a.csv, "CSV output of the level table")->capture_default_str();
  cmd.add_option("--normal-map", a.normal_map, "normal map scale K (bakeNormalMaps) of the image comparison")
      ->capture_default_str();
  cmd.add_option("--image-size", a.image_size, "side of the image comparison's renders")->capture_default_str();
  cmd.add_flag("--json", a.json, "print one JSON object instead of the text (keys: README, JSON output)");
}

// A mesh's chain and the seconds of three builds: one level, the chain, the chain with coarse_budget_tries 1.
struct TimedChain {
  std::vector<GeometryImage> levels;
  BuildReport report;
  double one_s = 0, chain_s = 0, fast_s = 0;
  size_t fast_levels = 0;  // levels of the chain with coarse_budget_tries 1
};

// The three builds of TimedChain from `options` (levels overridden), in that order; the first build error.
Result<TimedChain> buildTimedChain(const Mesh& mesh, const BuildOptions& options) {
  TimedChain c;
  BuildOptions one = options, chain = options;
  one.levels = 1;
  chain.levels = 0;
  auto t0 = std::chrono::steady_clock::now();
  auto single = buildLevels(mesh, one);
  c.one_s = secondsSince(t0);
  if (!single) return single.error();
  t0 = std::chrono::steady_clock::now();
  auto levels = buildLevels(mesh, chain, nullProgress(), &c.report);
  c.chain_s = secondsSince(t0);
  if (!levels) return levels.error();
  BuildOptions fast = chain;
  fast.coarse_budget_tries = 1;
  t0 = std::chrono::steady_clock::now();
  auto fast_levels = buildLevels(mesh, fast);
  c.fast_s = secondsSince(t0);
  if (!fast_levels) return fast_levels.error();
  c.levels = std::move(*levels);
  c.fast_levels = fast_levels->size();
  return c;
}

// A mesh's figures beside its level rows: its chain's build times against one level's, the normal map's.
struct ChainFigures {
  std::string mesh;
  size_t levels = 0, fast_levels = 0;  // of the chain, and of the chain with coarse_budget_tries 1
  double one_s = 0, chain_s = 0, fast_s = 0;
  std::string chain_end;
  NormalMapFigures normal_map;
  double chainPerOne() const { return chain_s / one_s; }
  double fastPerOne() const { return fast_s / one_s; }
};

// Every mesh's level rows and chain figures, in the order of --meshes.
struct LodRun {
  std::vector<LevelRow> rows;
  std::vector<ChainFigures> chains;
};

// The level table's header line.
void printLevelHeader() {
  std::printf("%-16s %5s %9s %8s %9s %9s %8s | %10s %9s %8s %7s\n", "mesh", "level", "size", "defined", "triangles",
              "geometry", "normal", "meshopt tri", "geometry", "normal", "delta");
}

// One line of the level table, flushed.
void printLevelRow(const LevelRow& r) {
  std::printf("%-16s %5zu %4dx%-4d %8zu %9zu %6.2f dB %5.2f dB | %10zu %6.2f dB %5.2f dB %+6.2f\n", r.mesh.c_str(),
              r.level, r.width, r.height, r.defined, r.triangles, r.geometry_psnr, r.normal_psnr,
              r.simplified_triangles, r.simplified_geometry_psnr, r.simplified_normal_psnr,
              r.geometry_psnr - r.simplified_geometry_psnr);
  std::fflush(stdout);
}

// One row per level of `chain` (appended to `rows`, printed unless `quiet`): its PSNRs against `mesh` with
// `samples` samples per surface, beside meshopt_simplify's at the level's triangle count.
void benchLevels(const Mesh& mesh, const std::string& name, const TimedChain& chain, size_t samples,
                 std::vector<LevelRow>& rows, bool quiet) {
  for (size_t k = 0; k < chain.levels.size(); ++k) {
    const GeometryImage& level = chain.levels[k];
    const LevelReport& figures = chain.report.levels[k];
    LevelRow r{name, k, figures.width, figures.height, figures.defined_samples, figures.triangles};
    const DistanceReport d = compareWithMcgim(mesh, level, samples);
    r.geometry_psnr = d.geometry_psnr;
    r.normal_psnr = d.normal_psnr;
    const Mesh s = simplified(mesh, r.triangles);
    r.simplified_triangles = s.faces.size();
    CompareOptions co;
    co.samples = samples;
    const DistanceReport m = compareSurfaces(mesh, {}, s, {}, co);
    r.simplified_geometry_psnr = m.geometry_psnr;
    r.simplified_normal_psnr = m.normal_psnr;
    if (!quiet) printLevelRow(r);
    rows.push_back(r);
  }
}

// The chain and normal map lines of a mesh.
void printChainFigures(const ChainFigures& c, const LodArgs& a) {
  std::printf(
      "%-16s chain of %zu levels built in %.2f s, one level in %.2f s: x%.2f (x%.2f with --level-tries 1, "
      "%zu levels)%s%s\n",
      c.mesh.c_str(), c.levels, c.chain_s, c.one_s, c.chainPerOne(), c.fastPerOne(), c.fast_levels,
      c.chain_end.empty() ? "" : "; ", c.chain_end.c_str());
  std::printf(
      "%-16s image PSNR against the source at %dx%d, level %zu (the coarsest within %g pixel): %.2f dB "
      "shaded, %.2f dB with its %dx normal map\n",
      c.mesh.c_str(), a.image_size, a.image_size, c.normal_map.level, a.pixel_error, c.normal_map.plain_psnr,
      c.normal_map.mapped_psnr, a.normal_map);
}

// The rows and chain figures of the mesh at `path` (appended to `run`, printed unless --json); its chain is moved
// to `scene_levels` when it is --scene-mesh.
Status benchMesh(Engine& engine, const std::string& path, const LodArgs& a, LodRun& run,
                 std::optional<std::vector<GeometryImage>>& scene_levels) {
  auto mesh = loadMesh(path);
  if (!mesh) return mesh.error();
  auto chain = buildTimedChain(*mesh, a.options);
  if (!chain) return chain.error();
  const std::string name = std::filesystem::path(path).stem().string();
  benchLevels(*mesh, name, *chain, a.samples, run.rows, a.json);
  ChainFigures c{.mesh = name,
                 .levels = chain->levels.size(),
                 .fast_levels = chain->fast_levels,
                 .one_s = chain->one_s,
                 .chain_s = chain->chain_s,
                 .fast_s = chain->fast_s,
                 .chain_end = chain->report.chain_end};
  auto nm = benchNormalMap(engine, *mesh, chain->levels, a.normal_map, a.image_size, a.pixel_error);
  if (!nm) return nm.error();
  c.normal_map = *nm;
  if (!a.json) printChainFigures(c, a);
  run.chains.push_back(std::move(c));
  if (path == a.scene_mesh) scene_levels = std::move(chain->levels);
  return okStatus();
}

// The level table as CSV at `path`.
void writeLevelCsv(const std::vector<LevelRow>& rows, const std::string& path) {
  std::ofstream csv(path);
  csv << "mesh,level,width,height,defined,triangles,geometry_psnr,normal_psnr,meshopt_triangles,"
         "meshopt_geometry_psnr,meshopt_normal_psnr\n";
  for (const LevelRow& r : rows)
    csv << r.mesh << ',' << r.level << ',' << r.width << ',' << r.height << ',' << r.defined << ',' << r.triangles
        << ',' << r.geometry_psnr << ',' << r.normal_psnr << ',' << r.simplified_triangles << ','
        << r.simplified_geometry_psnr << ',' << r.simplified_normal_psnr << '\n';
}

// The scene's figures and where they were measured.
struct LodScene {
  int width = 0, height = 0;
  std::string device;
  SceneFigures figures;
};

// The scene of --scene-mesh's chain `levels` at --size: frame times with LOD against level 0 everywhere;
// BadUsage for a --size that is not WIDTHxHEIGHT.
Result<LodScene> lodScene(Engine& engine, const std::vector<GeometryImage>& levels, const LodArgs& a) {
  LodScene scene;
  if (std::sscanf(a.size.c_str(), "%dx%d", &scene.width, &scene.height) != 2 || scene.width < 1 || scene.height < 1)
    return makeError(ErrorCode::BadUsage, "--size " + a.size + ": expected WIDTHxHEIGHT");
  auto f = benchScene(engine, levels, a.side, scene.width, scene.height, a.frames, a.pixel_error);
  if (!f) return f.error();
  scene.device = engine.device->name();
  scene.figures = std::move(*f);
  return scene;
}

// The scene's two lines: the instances and levels, the frame times.
void printLodScene(const LodScene& scene, const LodArgs& a) {
  const SceneFigures& f = scene.figures;
  std::printf("scene              %d instances of %s at %dx%d on %s; instances per level:", a.side * a.side,
              a.scene_mesh.c_str(), scene.width, scene.height, scene.device.c_str());
  for (size_t n : f.instances_per_level) std::printf(" %zu", n);
  std::printf(
      "\nframe              LOD (%g pixel) %.2f ms, %zu triangles; level 0 everywhere %.2f ms, %zu triangles: "
      "x%.2f faster\n",
      a.pixel_error, f.lod_ms, f.lod_triangles, f.finest_ms, f.finest_triangles, f.finestPerLod());
}

// A level row as JSON: PSNRs in dB, null where infinite.
nlohmann::json levelRowJson(const LevelRow& r) {
  return {{"mesh", r.mesh},
          {"level", r.level},
          {"width", r.width},
          {"height", r.height},
          {"defined_samples", r.defined},
          {"triangles", r.triangles},
          {"geometry_psnr_db", finiteOrNull(r.geometry_psnr)},
          {"normal_psnr_db", finiteOrNull(r.normal_psnr)},
          {"meshopt_triangles", r.simplified_triangles},
          {"meshopt_geometry_psnr_db", finiteOrNull(r.simplified_geometry_psnr)},
          {"meshopt_normal_psnr_db", finiteOrNull(r.simplified_normal_psnr)},
          {"geometry_psnr_delta_db", finiteOrNull(r.geometry_psnr - r.simplified_geometry_psnr)}};
}

// A mesh's chain figures as JSON: ratios null where one level took no time, `chain_end` null when empty.
nlohmann::json chainJson(const ChainFigures& c) {
  return {{"mesh", c.mesh},
          {"levels", c.levels},
          {"chain_seconds", c.chain_s},
          {"one_level_seconds", c.one_s},
          {"chain_per_one_level", finiteOrNull(c.chainPerOne())},
          {"fast_chain_seconds", c.fast_s},
          {"fast_chain_per_one_level", finiteOrNull(c.fastPerOne())},
          {"fast_chain_levels", c.fast_levels},
          {"chain_end", c.chain_end.empty() ? nlohmann::json() : nlohmann::json(c.chain_end)},
          {"normal_map_level", c.normal_map.level},
          {"shaded_image_psnr_db", finiteOrNull(c.normal_map.plain_psnr)},
          {"normal_mapped_image_psnr_db", finiteOrNull(c.normal_map.mapped_psnr)}};
}

// The scene's figures as JSON.
nlohmann::json lodSceneJson(const LodScene& scene, const LodArgs& a) {
  const SceneFigures& f = scene.figures;
  return {{"instances", a.side * a.side},
          {"mesh", a.scene_mesh},
          {"width", scene.width},
          {"height", scene.height},
          {"device", scene.device},
          {"instances_per_level", f.instances_per_level},
          {"lod_ms", f.lod_ms},
          {"lod_triangles", f.lod_triangles},
          {"finest_ms", f.finest_ms},
          {"finest_triangles", f.finest_triangles},
          {"finest_per_lod", f.finestPerLod()}};
}

// `mcgim bench lod --json`'s object: the settings, `levels` (every level row), `chains` (per mesh), `scene`
// (null when --scene-mesh is not one of --meshes).
nlohmann::json lodBenchJson(const LodArgs& a, const LodRun& run, const std::optional<LodScene>& scene) {
  nlohmann::json levels = nlohmann::json::array(), chains = nlohmann::json::array();
  for (const LevelRow& r : run.rows) levels.push_back(levelRowJson(r));
  for (const ChainFigures& c : run.chains) chains.push_back(chainJson(c));
  return {{"meshes", a.meshes},
          {"samples", a.samples},
          {"budget", a.options.pack.budget},
          {"scene_mesh", a.scene_mesh},
          {"scene_side", a.side},
          {"frames", a.frames},
          {"pixel_error", a.pixel_error},
          {"size", a.size},
          {"normal_map_scale", a.normal_map},
          {"image_size", a.image_size},
          {"csv_file", a.csv},
          {"levels", levels},
          {"chains", chains},
          {"scene", scene ? lodSceneJson(*scene, a) : nlohmann::json()}};
}

// `mcgim bench lod`: the level table of every mesh, its CSV, then the scene, as text or (--json) one JSON object;
// an exit code.
int runLodBench(const LodArgs& a) {
  LodRun run;
  std::optional<std::vector<GeometryImage>> scene_levels;
  auto engine = createEngine({});
  if (!engine) return fail(engine.error());
  if (!a.json) printLevelHeader();
  for (const std::string& path : a.meshes)
    if (Status s = benchMesh(**engine, path, a, run, scene_levels); !s) return fail(s.error());
  writeLevelCsv(run.rows, a.csv);
  if (!a.json) std::printf("wrote %s\n", a.csv.c_str());
  std::optional<LodScene> scene;
  if (scene_levels) {
    auto s = lodScene(**engine, *scene_levels, a);
    if (!s) return fail(s.error());
    scene = std::move(*s);
  }
  if (a.json)
    printJson(lodBenchJson(a, run, scene));
  else if (scene)
    printLodScene(*scene, a);
  return 0;
}

}  // namespace

void addLodBench(CLI::App& bench, Handler& handler) {
  auto* cmd = bench.add_subcommand(
      "lod",
      "levels of detail: every level's PSNR beside meshoptimizer's simplifier, chain build time, LOD frame time");
  auto a = std::make_shared<LodArgs>();
  addLodOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runLodBench(*a); }; });
}

}  // namespace mcgim::cli
