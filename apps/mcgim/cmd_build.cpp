// mcgim build MESH -o OUT.exr: the whole builder pipeline (§4) for every level of detail (buildOne), with progress
// and every stage's figures.
#include <cstdio>

#include "build_one.h"
#include "cli.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "metrics.h"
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
  BuildSettings settings;
  bool quiet = false;
  bool json = false;  // one JSON object on stdout instead of the text (implies quiet)
};

// Declares the options of `mcgim build` on `cmd`, bound to `a`.
void addBuildCommandOptions(CLI::App& cmd, BuildArgs& a) {
  cmd.add_option("MESH", a.input, "input mesh (.obj .ply .off .gltf .glb)")->required();
  cmd.add_option("-o,--output", a.output, "output MCGIM (.exr, or .mcz for the compact form)")->required();
  addBuildSettings(cmd, a.settings);
  cmd.add_flag("--json", a.json, "print one JSON object instead of the text, no progress (keys: README, JSON output)");
  cmd.add_flag("-q,--quiet", a.quiet, "no progress display");
}

// The figures of a written build: the stages, level 0's quality, each coarser level that is not watertight, the
// levels, the normal maps; whether every level is watertight.
bool printBuildFigures(const BuildArgs& a, const BuiltMesh& built) {
  const std::vector<GeometryImage>& levels = built.levels;
  printBuildReport(built.report);
  bool watertight = printQuality(built.mesh, levels.front(), a.settings.samples);
  const MeshStats stats = measureMesh(built.mesh);
  for (size_t k = 1; k < levels.size(); ++k) {
    const Watertightness w = measureWatertightness(levels[k], stats);
    if (!w.watertight) std::printf("level %zu             NOT watertight: %s\n", k, w.reason.c_str());
    watertight = watertight && w.watertight;
  }
  printLevels(levels, &built.report);
  for (size_t k = 0; k < built.normal_maps.size(); ++k)
    std::printf("normal map         level %zu: %s (%dx scale)\n", k, built.normal_maps[k].c_str(),
                normalMapScale(levels, k, a.settings.normal_map));
  std::printf("wrote %s\n", a.output.c_str());
  return watertight;
}

// `mcgim build`: buildOne, then the figures; an exit code (1 when a level is not watertight).
int runBuild(const BuildArgs& a) {
  if (!isMcgimPath(a.output))
    return fail(makeError(ErrorCode::BadUsage, a.output + ": the output must be an .exr or .mcz file"));
  if (auto s = checkOutputPath(a.output, {a.input}); !s) return fail(s.error());
  if (auto s = checkBuildSettings(a.settings); !s) return fail(s.error());
  auto hash = sourceHash(a.input);
  if (!hash) return fail(hash.error());
  ConsoleProgress progress(a.quiet || a.json);
  auto built = buildOne(a.settings, a.input, a.output, *hash, progress, a.json ? stderr : stdout);
  if (!built) return fail(built.error());
  progress.stage("measure");
  progress.update(0);
  std::fflush(stderr);
  if (!a.json) return printBuildFigures(a, *built) ? 0 : 1;
  const nlohmann::json out = buildJson(a.settings, a.input, a.output, *built);
  printJson(out);
  return out["watertight"].get<bool>() ? 0 : 1;
}

}  // namespace

void addBuild(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("build", "build the MCGIM of a mesh");
  auto a = std::make_shared<BuildArgs>();
  addBuildCommandOptions(*cmd, *a);
  cmd->callback([&handler, a] { handler = [a] { return runBuild(*a); }; });
}

}  // namespace mcgim::cli
