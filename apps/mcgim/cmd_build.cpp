// mcgim build MESH -o OUT.exr: the whole builder pipeline (§4) for every level of detail, with progress and every
// stage's figures.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cli.h"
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

void addBuild(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("build", "build the MCGIM of a mesh");
  struct Args {
    std::string input, output;
    BuildOptions options;
    size_t samples = 1000000;
    int normal_map = 0;
    bool quiet = false;
    MczArgs mcz;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MESH", a->input, "input mesh (.obj .ply .off .gltf .glb)")->required();
  cmd->add_option("-o,--output", a->output, "output MCGIM (.exr, or .mcz for the compact form)")->required();
  addBuildOptions(*cmd, a->options);
  a->options.levels = 0;
  cmd->add_option("--levels", a->options.levels,
                  "levels of detail, each with at most a quarter of the samples of the one above (0: until the "
                  "coarsest has about 1,000 defined samples; 1: one image)")
      ->capture_default_str()
      ->check(CLI::Range(0, int(kMaxLevels)));
  cmd->add_option("--level-tries", a->options.coarse_budget_tries,
                  "budgets tried for each level from 2 on, the one of the lowest error kept (1: faster builds)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd->add_option("--normal-map", a->normal_map,
                  "also bake each level's normal map of the source's normals at about K times level 0's resolution, "
                  "written beside the output as STEM.normals<level>.png (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  addMczOptions(*cmd, a->mcz);
  cmd->add_option("--metric-samples", a->samples, "samples per surface for the PSNR figures (0: skip them)")
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "no progress display");
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (!isMcgimPath(a->output))
        return fail(makeError(ErrorCode::BadUsage, a->output + ": the output must be an .exr or .mcz file"));
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      ConsoleProgress progress(a->quiet);
      progress.stage("load");
      LoadReport load;
      auto mesh = loadMesh(a->input, {}, &load);
      if (!mesh) return fail(mesh.error());
      BuildReport report;
      auto levels = buildLevels(*mesh, a->options, progress, &report);
      if (!levels) return fail(levels.error());
      GeometryImage* image = &levels->front();
      std::optional<EncodeOptions> mcz;
      if (isMczPath(a->output)) {
        progress.stage("choose bits");
        MczArgs args = a->mcz;
        if (a->samples > 0) args.bits_options.samples = a->samples;
        auto options = chooseMczOptions(args, *image, &*mesh, a->output);
        if (!options) return fail(options.error());
        mcz = *options;
        for (GeometryImage& level : *levels)  // what the file holds is measured
          level = quantizePositions(level, quantizationFor(level, mcz->bits));
      }
      std::vector<std::pair<std::string, std::string>> maps;  // path, PNG bytes
      if (a->normal_map > 0) {
        progress.stage("normal maps");
        auto baked = bakeNormalMaps(*levels, *mesh, a->normal_map);
        if (!baked) return fail(baked.error());
        for (size_t k = 0; k < baked->size(); ++k) {
          RenderedImage png{(*baked)[k].width, (*baked)[k].height, std::move((*baked)[k].rgba), {}};
          maps.push_back({normalMapPath(a->output, k), encodePng(png)});
          if (maps.back().second.empty())
            return fail(makeError(ErrorCode::Io, maps.back().first + ": cannot encode PNG"));
        }
      }
      progress.stage("write");
      auto removeMaps = [&] {
        std::error_code ec;
        for (const auto& written : maps) std::filesystem::remove(written.first, ec);
      };
      for (const auto& [path, bytes] : maps)
        if (auto s = writeFileAtomically(path, bytes); !s) {
          removeMaps();
          return fail(s.error());
        }
      if (auto s = mcz ? writeMczReporting(*levels, a->output, *mcz) : writeMcgimLevels(*levels, a->output); !s) {
        removeMaps();
        return fail(s.error());
      }
      progress.stage("measure");
      progress.update(0);
      std::fflush(stderr);
      printBuildReport(report);
      bool watertight = printQuality(*mesh, *image, a->samples);
      const MeshStats stats = measureMesh(*mesh);
      for (size_t k = 1; k < levels->size(); ++k) {
        const Watertightness w = measureWatertightness((*levels)[k], stats);
        if (!w.watertight) std::printf("level %zu             NOT watertight: %s\n", k, w.reason.c_str());
        watertight = watertight && w.watertight;
      }
      printLevels(*levels, &report);
      for (size_t k = 0; k < maps.size(); ++k)
        std::printf("normal map         level %zu: %s (%dx scale)\n", k, maps[k].first.c_str(),
                    normalMapScale(*levels, k, a->normal_map));
      std::printf("wrote %s\n", a->output.c_str());
      return watertight ? 0 : 1;
    };
  });
}

}  // namespace mcgim::cli
