// mcgim pack MESH --png atlas.png [--budget N] [--charts N]: chartify, parametrize and pack (§4.1–4.3); the
// packed atlas as a PNG with the charts coloured (their rasterized footprints, i.e. their defined samples).
#include <cstdio>

#include "cli.h"
#include "debug_files.h"

namespace mcgim::cli {

void addPack(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("pack", "chartify, parametrize and pack a mesh (§4.3); write the atlas as a PNG");
  struct Args {
    std::string input, png;
    BuildOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MESH", a->input, "input mesh")->required();
  cmd->add_option("--png", a->png, "output PNG of the packed charts")->required();
  addBuildOptions(*cmd, a->options);
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (auto s = checkOutputPath(a->png, {a->input}); !s) return fail(s.error());
      auto mesh = loadMesh(a->input);
      if (!mesh) return fail(mesh.error());
      BuildReport report;
      Result<BuildArtifacts> built = makeError(ErrorCode::Internal, "not packed");
      {
        ConsoleProgress progress;
        built = buildUntil(*mesh, a->options, Stage::Pack, progress, &report);
        if (!built) return fail(built.error());
        progress.stage("write");
        const Mesh& charted = built->closed_mesh ? *built->closed_mesh : *mesh;  // the mesh the charts index
        if (auto s = writeLayoutPng(charted, built->charts, built->atlas, built->layout, a->png); !s)
          return fail(s.error());
      }
      const Layout& layout = built->layout;
      const double stretch = report.stretch_efficiency;
      if (report.closed_holes > 0)
        std::printf("closed holes       %zu (%zu faces; too small for the budget)\n", report.closed_holes,
                    report.closed_hole_faces);
      printSeedTries(report.seed_tries, report.seed);
      std::printf(
          "charts             %zu\nstretch efficiency %.2f%%; %.2f%% as packed\n"
          "dimensions         %dx%d = %d samples (budget %zu)\n"
          "defined samples    %zu (%zu before %zu charts grew into free space)\npacking efficiency %.2f%% (%.2f%%)\n"
          "scale              %.6g samples per uv unit (%d attempts, %d at coarser budgets)\n",
          layout.placements.size(), 100 * stretch, 100 * layout.stretch_efficiency, layout.width, layout.height,
          layout.width * layout.height, a->options.pack.budget, layout.defined_samples, layout.walk_defined_samples,
          layout.grown_charts, 100 * layout.packing_efficiency, 100 * layout.walk_packing_efficiency, layout.scale,
          layout.scale_attempts, layout.coarse_attempts);
      std::printf("wrote %s\n", a->png.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
