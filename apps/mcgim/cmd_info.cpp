// mcgim info FILE: statistics of a mesh (load report, topology) or of an MCGIM (grid, charts, reconstruction).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "json_report.h"
#include "mcgim_file.h"
#include "reconstruct.h"

namespace mcgim::cli {

namespace {

// `info` of an MCGIM file as JSON (the text's figures).
nlohmann::json mcgimJson(const std::string& path, const std::vector<GeometryImage>& levels) {
  const GeometryImage& image = levels.front();
  nlohmann::json out = {{"file", path},
                        {"kind", "mcgim"},
                        {"source", image.source},
                        {"attributes", image.attributes},
                        {"width", image.width},
                        {"height", image.height},
                        {"charts", image.chart_count},
                        {"quantization", nullptr},
                        {"file_size_bytes", nullptr},
                        {"reconstruction", toJson(measureReconstruction(image))},
                        {"levels", levelsJson(levels)},
                        {"reconstruction_mesh", toJson(measureMesh(reconstructionMesh(image, /*weld=*/true)))}};
  if (const auto& q = image.quantization) out["quantization"] = {{"bits", q->bits}, {"step", q->step}};
  std::error_code ec;
  if (const auto bytes = std::filesystem::file_size(path, ec); !ec) out["file_size_bytes"] = uintmax_t(bytes);
  return out;
}

// `info` of a mesh file as JSON.
nlohmann::json meshJson(const std::string& path, const Mesh& mesh, const LoadReport& report) {
  nlohmann::json out = {{"file", path},
                        {"kind", "mesh"},
                        {"load", toJson(report)},
                        {"mesh", toJson(measureMesh(mesh))},
                        {"corner_uvs", !mesh.corner_uvs.empty()},
                        {"texture", nullptr}};
  if (!mesh.texture_path.empty()) out["texture"] = mesh.texture_path;
  if (!mesh.texture_data.empty()) out["texture"] = "embedded";
  return out;
}

}  // namespace

void addInfo(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("info", "print the statistics of a mesh or an MCGIM");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("FILE", *path, "mesh (.obj .ply .off .gltf .glb) or MCGIM (.exr .mcz)")->required();
  cmd->add_flag("--json", *json, "print one JSON object instead of the text (keys: README, JSON output)");
  cmd->callback([&handler, path, json] {
    handler = [path, json]() -> int {
      if (isMcgimPath(*path)) {
        auto levels = readMcgimLevels(*path);
        if (!levels) return fail(levels.error());
        if (*json) {
          printJson(mcgimJson(*path, *levels));
          return 0;
        }
        const GeometryImage* image = &levels->front();
        ReconstructionStats r = measureReconstruction(*image);
        std::printf("file               %s\nsource             %s\n", path->c_str(), image->source.c_str());
        for (const auto& [k, v] : image->attributes) std::printf("%-18s %s\n", k.c_str(), v.c_str());
        if (const auto& q = image->quantization) {
          const double diagonal = measureMesh(reconstructionMesh(*image, /*weld=*/false)).bbox.diagonal();
          std::printf("quantization       %d bits per coordinate, step %g (%.3g of the diagonal)\n", q->bits,
                      double(q->step), diagonal > 0 ? double(q->step) / diagonal : 0.0);
        }
        size_t defined = 0;  // of every level
        for (const GeometryImage& level : *levels) defined += countDefined(level);
        std::error_code ec;
        if (const auto bytes = std::filesystem::file_size(*path, ec); !ec)
          std::printf("file size          %ju bytes (%.2f bits per defined sample of all levels)\n", uintmax_t(bytes),
                      8.0 * double(bytes) / double(std::max<size_t>(1, defined)));
        std::printf("dimensions         %dx%d = %zu samples\ncharts             %u\n", image->width, image->height,
                    r.samples, image->chart_count);
        std::printf(
            "defined samples    %zu\nunique vertices    %zu\ntriangles          %zu (%zu degenerate)\n"
            "packing efficiency %.2f%%\n",
            r.defined_samples, r.unique_vertices, r.triangles, r.degenerate_triangles, 100 * r.packing_efficiency);
        printLevels(*levels, nullptr);
        Mesh welded = reconstructionMesh(*image, /*weld=*/true);
        std::printf("-- reconstruction of level 0 (welded) --\n");
        printMeshStats(measureMesh(welded));
        return 0;
      }
      LoadReport report;
      auto mesh = loadMesh(*path, {}, &report);
      if (!mesh) return fail(mesh.error());
      if (*json) {
        printJson(meshJson(*path, *mesh, report));
        return 0;
      }
      std::printf("file               %s\n", path->c_str());
      printLoadReport(report);
      printMeshStats(measureMesh(*mesh));
      if (!mesh->corner_uvs.empty()) std::printf("texture coords     per corner\n");
      if (!mesh->texture_path.empty()) std::printf("texture            %s\n", mesh->texture_path.c_str());
      if (!mesh->texture_data.empty())
        std::printf("texture            embedded, %zu bytes\n", mesh->texture_data.size());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
