// mcgim build MESH -o OUT.exr: the whole builder pipeline (§4) for every level of detail, with progress and every
// stage's figures.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "camera.h"
#include "cli.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "metrics.h"
#include "png.h"
#include "reconstruct.h"
#include "texture.h"

namespace mcgim::cli {

bool printQuality(const Mesh& mesh, const GeometryImage& image, size_t samples) {
  Watertightness w = measureWatertightness(image, measureMesh(mesh));
  std::printf("watertight         %s\n", w.watertight ? "yes" : ("NO: " + w.reason).c_str());
  if (samples > 0) {
    DistanceReport d = compareWithMcgim(mesh, image, samples);
    std::printf("geometry PSNR      %.2f dB\nnormal PSNR        %.2f dB (shading normals %.2f dB)\n", d.geometry_psnr,
                d.normal_psnr, d.shading_normal_psnr);
  }
  return w.watertight;
}

namespace {

// The options of `mcgim build`.
struct BuildArgs {
  std::string input, output;
  BuildOptions options;
  size_t samples = 1000000;
  int normal_map = 0;
  bool quiet = false;
  bool json = false;  // one JSON object on stdout instead of the text (implies quiet)
  std::string up;     // recorded in the header for render and view (empty: none)
  MczArgs mcz;
};

// Declares the options of `mcgim build` on `cmd`, bound to `a` (--levels defaults to 0: the whole chain).
void addBuildCommandOptions(CLI::App& cmd, BuildArgs& a) {
  cmd.add_option("MESH", a.input, "input mesh (.obj .ply .off .gltf .glb)")->required();
  cmd.add_option("-o,--output", a.output, "output MCGIM (.exr, or .mcz for the compact form)")->required();
  addBuildOptions(cmd, a.options);
  a.options.levels = 0;
  cmd.add_option("--levels", a.options.levels,
                 "levels of detail, each with at most a quarter of the samples of the one above (0: until the "
                 "coarsest has about 1,000 defined samples; 1: one image)")
      ->capture_default_str()
      ->check(CLI::Range(0, int(kMaxLevels)));
  cmd.add_option("--level-tries", a.options.coarse_budget_tries,
                 "budgets tried for each level from 2 on, the one of the lowest error kept (1: faster builds)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd.add_option("--normal-map", a.normal_map,
                 "also bake each level's normal map of the source's normals at about K times level 0's resolution, "
                 "written beside the output as STEM.normals<level>.png (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd.add_flag("--json", a.json, "print one JSON object instead of the text, no progress (keys: README, JSON output)");
  cmd.add_option("--up", a.up, "record the mesh's up axis (+x -x +y -y +z -z) for render and view");
  addMczOptions(cmd, a.mcz);
  cmd.add_option("--metric-samples", a.samples, "samples per surface for the PSNR figures (0: skip them)")
      ->capture_default_str();
  cmd.add_flag("-q,--quiet", a.quiet, "no progress display");
}

using NamedPng = std::pair<std::string, std::string>;  // path, PNG bytes

// The .mcz encoding of the flags (chooseMczOptions for level 0 against `mesh`, --metric-samples samples), every
// level of `levels` quantized at its bits in place: what the file holds is measured.
Result<EncodeOptions> quantizeForMcz(const BuildArgs& a, const Mesh& mesh, std::vector<GeometryImage>& levels) {
  MczArgs args = a.mcz;
  if (a.samples > 0) args.bits_options.samples = a.samples;
  auto options = chooseMczOptions(args, levels.front(), &mesh, a.output, a.json ? stderr : stdout);
  if (!options) return options.error();
  for (GeometryImage& level : levels) level = quantizePositions(level, quantizationFor(level, options->bits));
  return *options;
}

// Each level's normal map of `mesh` at about `scale` times level 0's resolution (bakeNormalMaps), PNG-encoded,
// with its path beside `output`.
Result<std::vector<NamedPng>> encodeNormalMaps(const std::vector<GeometryImage>& levels, const Mesh& mesh, int scale,
                                               const std::string& output) {
  auto baked = bakeNormalMaps(levels, mesh, scale);
  if (!baked) return baked.error();
  std::vector<NamedPng> maps;
  for (size_t k = 0; k < baked->size(); ++k) {
    maps.push_back({normalMapPath(output, k), encodePng((*baked)[k])});
    if (maps.back().second.empty()) return makeError(ErrorCode::Io, maps.back().first + ": cannot encode PNG");
  }
  return maps;
}

// The normal maps, then the MCGIM at `output` (.mcz with `mcz`, else .exr), each atomically; when a write fails
// every map is removed.
Status writeBuildOutputs(const std::vector<NamedPng>& maps, const std::vector<GeometryImage>& levels,
                         const std::string& output, const std::optional<EncodeOptions>& mcz, std::FILE* log) {
  auto removeMaps = [&] {
    std::error_code ec;
    for (const auto& written : maps) std::filesystem::remove(written.first, ec);
  };
  for (const auto& [path, bytes] : maps)
    if (auto s = writeFileAtomically(path, bytes); !s) {
      removeMaps();
      return s;
    }
  if (auto s = mcz ? writeMczReporting(levels, output, *mcz, log) : writeMcgimLevels(levels, output); !s) {
    removeMaps();
    return s;
  }
  return okStatus();
}

// The figures of a written build: the stages, level 0's quality, each coarser level that is not watertight, the
// levels, the normal maps; whether every level is watertight.
bool printBuildFigures(const BuildArgs& a, const Mesh& mesh, const std::vector<GeometryImage>& levels,
                       const BuildReport& report, const std::vector<NamedPng>& maps) {
  printBuildReport(report);
  bool watertight = printQuality(mesh, levels.front(), a.samples);
  const MeshStats stats = measureMesh(mesh);
  for (size_t k = 1; k < levels.size(); ++k) {
    const Watertightness w = measureWatertightness(levels[k], stats);
    if (!w.watertight) std::printf("level %zu             NOT watertight: %s\n", k, w.reason.c_str());
    watertight = watertight && w.watertight;
  }
  printLevels(levels, &report);
  for (size_t k = 0; k < maps.size(); ++k)
    std::printf("normal map         level %zu: %s (%dx scale)\n", k, maps[k].first.c_str(),
                normalMapScale(levels, k, a.normal_map));
  std::printf("wrote %s\n", a.output.c_str());
  return watertight;
}

// printBuildFigures as one JSON object: the build report, level 0's watertightness and PSNRs against the
// source, every level (with its watertightness), the normal maps, the output; whether every level is watertight.
bool printBuildJson(const BuildArgs& a, const Mesh& mesh, const std::vector<GeometryImage>& levels,
                    const BuildReport& report, const std::vector<NamedPng>& maps) {
  nlohmann::json out = {{"input", a.input}, {"output", a.output}, {"build", toJson(report)}};
  const MeshStats stats = measureMesh(mesh);
  nlohmann::json per_level = levelsJson(levels);
  bool watertight = true;
  for (size_t k = 0; k < levels.size(); ++k) {
    const Watertightness w = measureWatertightness(levels[k], stats);
    per_level[k]["watertight"] = w.watertight;
    if (k < report.levels.size()) per_level[k]["seconds"] = report.levels[k].seconds;
    watertight = watertight && w.watertight;
  }
  out["levels"] = per_level;
  out["watertight"] = watertight;
  out["quality"] = nullptr;
  if (a.samples > 0) out["quality"] = toJson(compareWithMcgim(mesh, levels.front(), a.samples));
  nlohmann::json normal_maps = nlohmann::json::array();
  for (size_t k = 0; k < maps.size(); ++k)
    normal_maps.push_back({{"level", k}, {"path", maps[k].first}, {"scale", normalMapScale(levels, k, a.normal_map)}});
  out["normal_maps"] = normal_maps;
  out["mcz_bits"] = levels.front().quantization ? nlohmann::json(levels.front().quantization->bits) : nlohmann::json();
  printJson(out);
  return watertight;
}

// `mcgim build`: load, build the chain, choose the .mcz bits, bake the normal maps, write, measure; an exit code
// (1 when a level is not watertight).
int runBuild(const BuildArgs& a) {
  if (!isMcgimPath(a.output))
    return fail(makeError(ErrorCode::BadUsage, a.output + ": the output must be an .exr or .mcz file"));
  if (auto s = checkOutputPath(a.output, {a.input}); !s) return fail(s.error());
  std::optional<UpAxis> up;
  if (!a.up.empty()) {
    auto parsed = parseUpOption(a.up);
    if (!parsed) return fail(parsed.error());
    up = *parsed;
  }
  ConsoleProgress progress(a.quiet || a.json);
  progress.stage("load");
  LoadReport load;
  auto mesh = loadMesh(a.input, {}, &load);
  if (!mesh) return fail(mesh.error());
  BuildReport report;
  auto levels = buildLevels(*mesh, a.options, progress, &report);
  if (!levels) return fail(levels.error());
  if (up)
    for (GeometryImage& level : *levels) level.attributes[kUpAttribute] = upAxisName(*up);
  std::optional<EncodeOptions> mcz;
  if (isMczPath(a.output)) {
    progress.stage("choose bits");
    auto options = quantizeForMcz(a, *mesh, *levels);
    if (!options) return fail(options.error());
    mcz = *options;
  }
  std::vector<NamedPng> maps;
  if (a.normal_map > 0) {
    progress.stage("normal maps");
    auto encoded = encodeNormalMaps(*levels, *mesh, a.normal_map, a.output);
    if (!encoded) return fail(encoded.error());
    maps = std::move(*encoded);
  }
  progress.stage("write");
  if (auto s = writeBuildOutputs(maps, *levels, a.output, mcz, a.json ? stderr : stdout); !s) return fail(s.error());
  progress.stage("measure");
  progress.update(0);
  std::fflush(stderr);
  const bool watertight =
      a.json ? printBuildJson(a, *mesh, *levels, report, maps) : printBuildFigures(a, *mesh, *levels, report, maps);
  return watertight ? 0 : 1;
}

}  // namespace

void addBuild(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("build", "build the MCGIM of a mesh");
  auto a = std::make_shared<BuildArgs>();
  addBuildCommandOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runBuild(*a); }; });
}

}  // namespace mcgim::cli
