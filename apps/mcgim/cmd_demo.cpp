// mcgim demo MESH --out-dir DIR: the README's main job. Loads the mesh and prints its statistics, builds its
// MCGIM with the default options, checks the MCGIM file round trip, measures it and renders it to a PNG.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "cli.h"
#include "mcgim_file.h"

namespace mcgim::cli {

namespace {

bool sameImage(const GeometryImage& a, const GeometryImage& b) {
  if (a.width != b.width || a.height != b.height || a.chart != b.chart || a.chart_count != b.chart_count) return false;
  for (size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      float x = a.position[i][k], y = b.position[i][k];
      if (std::isnan(x) != std::isnan(y) || (!std::isnan(x) && std::memcmp(&x, &y, sizeof x) != 0)) return false;
    }
  return true;
}

}  // namespace

void addDemo(CLI::App& app, Handler& handler) {
  auto* cmd =
      app.add_subcommand("demo", "load a mesh, build its MCGIM, check the file round trip, measure and render it");
  struct Args {
    std::string input, out_dir = "demo", up, view;
    BuildOptions options;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MESH", a->input, "input mesh")->required();
  cmd->add_option("--out-dir", a->out_dir, "folder for the outputs (created)")->capture_default_str();
  cmd->add_option("--up", a->up, "the mesh's up axis (+x -x +y -y +z -z; default +y), recorded in demo.exr");
  cmd->add_option("--view", a->view, "camera yaw,pitch in degrees about the up axis (default 30,20)");
  addBuildOptions(*cmd, a->options);
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      CameraOptions camera;
      if (!a->up.empty()) {
        auto up = parseUpOption(a->up);
        if (!up) return fail(up.error());
        camera.up = *up;
      }
      if (!a->view.empty()) {
        auto view = parseView(a->view);
        if (!view) return fail(view.error());
        camera.yaw_deg = view->first;
        camera.pitch_deg = view->second;
      }
      std::error_code ec;
      std::filesystem::create_directories(a->out_dir, ec);
      if (ec) return fail(makeError(ErrorCode::BadUsage, a->out_dir + ": cannot create the folder: " + ec.message()));
      LoadReport load;
      auto mesh = loadMesh(a->input, {}, &load);
      if (!mesh) return fail(mesh.error());
      std::printf("== %s\n", a->input.c_str());
      printLoadReport(load);
      printMeshStats(measureMesh(*mesh));

      BuildReport report;
      Result<GeometryImage> image = makeError(ErrorCode::Internal, "");
      {
        ConsoleProgress progress;
        image = build(*mesh, a->options, progress, &report);
      }
      if (!image) return fail(image.error());
      if (!a->up.empty()) image->attributes[kUpAttribute] = upAxisName(camera.up);
      std::printf("== MCGIM\n");
      printBuildReport(report);

      std::string exr = (std::filesystem::path(a->out_dir) / "demo.exr").string();
      if (auto s = writeMcgim(*image, exr); !s) return fail(s.error());
      auto back = readMcgim(exr);
      if (!back) return fail(back.error());
      bool round_trip = sameImage(*image, *back);
      std::printf("file round trip    %s (%s)\n", round_trip ? "exact" : "MISMATCH", exr.c_str());
      bool watertight = printQuality(*mesh, *image, 1000000);

      std::string png = (std::filesystem::path(a->out_dir) / "demo.png").string();
      int rendered = renderToPng(*image, png, "shaded", camera);
      return round_trip && watertight && rendered == 0 ? 0 : 1;
    };
  });
}

}  // namespace mcgim::cli
