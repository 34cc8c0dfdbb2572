// mcgim chartify MESH -o charts.ply [--charts N]: the §4.1 charts as per-face colours.
// mcgim chartify MESH --param -o atlas.obj: also the §4.2 parametrization, the mesh with chart-local UVs laid
// side by side, for any viewer.
#include <cstdio>

#include "cli.h"
#include "debug_files.h"

namespace mcgim::cli {

void addChartify(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("chartify", "chartify a mesh (§4.1); write the charts as a coloured PLY");
  struct Args {
    std::string input, output;
    bool param = false;
    BuildOptions options;  // chartify and parametrize only
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MESH", a->input, "input mesh")->required();
  cmd->add_option("-o,--output", a->output, "output: PLY with per-face chart colours, or with --param an OBJ with UVs")
      ->required();
  cmd->add_flag("--param", a->param, "also parametrize (§4.2) and write the mesh with chart UVs (OBJ)");
  cmd->add_option("--charts", a->options.chartify.charts, "requested number of charts")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--budget", a->options.pack.budget, "the sample budget the small holes are closed for (as build)")
      ->capture_default_str()
      ->check(CLI::Range(size_t(16), size_t(1) << 30));
  cmd->add_option("--close-holes", a->options.close_holes.min_samples,
                  "close mesh holes expected to get fewer samples than this at the budget (as build); 0 keeps all")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--seed", a->options.chartify.seed, "random seed")->capture_default_str();
  cmd->add_option("--lambda", a->options.chartify.lambda, "normal/distance weight (§4.1)")->capture_default_str();
  cmd->add_flag("!--no-smooth-boundaries", a->options.chartify.smooth_boundaries,
                "keep the chart boundaries as §4.1 grows them (no smoothing of one-face teeth)");
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      auto mesh = loadMesh(a->input);
      if (!mesh) return fail(mesh.error());
      ConsoleProgress progress;
      BuildReport report;
      auto built = buildUntil(*mesh, a->options, a->param ? Stage::Parametrize : Stage::Chartify, progress, &report);
      if (!built) return fail(built.error());
      const Mesh& charted = built->closed_mesh ? *built->closed_mesh : *mesh;  // the mesh the charts index
      const Charts& charts = built->charts;
      ChartifyMetrics m = measureCharts(charts);
      std::optional<Atlas> atlas;
      if (a->param) atlas = std::move(built->atlas);
      progress.stage("write");
      Status written =
          atlas ? writeAtlasObj(charted, charts, *atlas, a->output) : writeChartColoredPly(charted, charts, a->output);
      if (!written) return fail(written.error());
      progress.stage("");
      if (report.closed_holes > 0)
        std::printf("closed holes       %zu (%zu faces, in the file; too small for the budget)\n", report.closed_holes,
                    report.closed_hole_faces);
      std::printf(
          "charts             %zu (%d iterations, %s)\nmean planarity     %.4g\nmax compactness    %.4g\n"
          "cut-nodes          %zu\ncut-paths          %zu\nsmoothed faces     %zu\n",
          m.charts, m.iterations, m.converged ? "converged" : (m.cycled ? "cycle" : (m.capped ? "capped" : "-")),
          m.mean_planarity, m.max_compactness, charts.cut_nodes.size(), charts.cut_paths.size(), m.smoothed_faces);
      if (atlas)
        std::printf(
            "stretch efficiency %.2f%%\nflipped triangles  %zu\nboundary overlaps  %zu\nrepairs            %zu\n",
            100 * atlas->stretch_efficiency, atlas->flipped_triangles, atlas->boundary_overlaps, atlas->repairs);
      std::printf("wrote %s\n", a->output.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
