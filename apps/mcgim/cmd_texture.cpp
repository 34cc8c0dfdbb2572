// mcgim texture MCGIM --from SOURCE -o TEX.png: the k× texture of an MCGIM with implicit texture coordinates
// (Figure 10, builder/texture.h): the source mesh's texture through its UVs, a 3D checkerboard, or its normals.
#include <cstdio>
#include <filesystem>

#include "cli.h"
#include "png.h"
#include "texture.h"

namespace mcgim::cli {

void addTexture(CLI::App& app, Handler& handler) {
  auto* cmd =
      app.add_subcommand("texture", "make the k× texture of an MCGIM (implicit texture coordinates, Figure 10)");
  struct Args {
    std::string input, source, output, signal = "source", source_texture;
    TextureOptions texture;
    BuildOptions build;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MCGIM", a->input, "MCGIM (.exr), or a mesh (built first)")->required();
  cmd->add_option("--from", a->source, "source mesh whose signal is transferred (default: the MCGIM's source)");
  cmd->add_option("-o,--output", a->output, "output PNG (alpha = coverage: 255 inside, 128 guard, 0 dilated)")
      ->required();
  cmd->add_option("--scale", a->texture.scale, "k: texels per sample spacing")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_option("--signal", a->signal, "source | checker | normals")->capture_default_str();
  cmd->add_option("--source-texture", a->source_texture, "image for the source's UVs (default: its material's)");
  cmd->add_option("--guard", a->texture.guard, "rings of extrapolated texels around the charts")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--checker-cells", a->texture.checker_cells, "checkerboard cells along the bounding-box diagonal")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  addBuildOptions(*cmd, a->build);
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      std::vector<std::string> inputs{a->input};
      if (!a->source.empty()) inputs.push_back(a->source);
      if (auto s = checkOutputPath(a->output, inputs); !s) return fail(s.error());
      auto signal = parseTextureSignal(a->signal);
      if (!signal) return fail(signal.error());
      a->texture.signal = *signal;
      ConsoleProgress progress;
      auto image = loadOrBuild(a->input, a->build, progress);
      if (!image) return fail(image.error());
      Mesh source;
      RgbaImage source_texture;
      if (*signal != TextureSignal::Checker) {
        std::string from = a->source.empty() ? image->source : a->source;
        if (from.empty() || !std::filesystem::is_regular_file(from))
          return fail(makeError(ErrorCode::BadUsage, "texture signal " + a->signal + " needs --from SOURCE_MESH" +
                                                         (from.empty() ? "" : " (" + from + " not found)")));
        auto mesh = loadMesh(from);
        if (!mesh) return fail(mesh.error());
        source = std::move(*mesh);
        if (!a->source_texture.empty()) {
          source.texture_data.clear();
          source.texture_path = a->source_texture;
        }
        if (*signal == TextureSignal::Source) {
          auto tex = loadSourceTexture(source);
          if (!tex) return fail(tex.error());
          source_texture = std::move(*tex);
        }
      }
      progress.stage("texture");
      TextureReport report;
      auto texture = transferTexture(*image, source, source_texture, a->texture, &report);
      progress.stage("");
      if (!texture) return fail(texture.error());
      if (auto s = writePng(*texture, a->output); !s) return fail(s.error());
      std::printf(
          "texture %dx%d (k = %d, %s) of the %dx%d MCGIM: %zu inside, %zu guard, %zu dilated texels, %.2f s: %s\n",
          texture->width, texture->height, a->texture.scale, a->signal.c_str(), image->width, image->height,
          report.inside_texels, report.guard_texels, report.dilated_texels, report.seconds, a->output.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
