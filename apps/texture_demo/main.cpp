// texture-demo: Figure 10 on spot. Builds the MCGIM of a textured mesh (assets/spot.glb by default, the whole §4
// pipeline), transfers its texture onto the implicit MCGIM parametrization (builder/texture.h) and renders, headless,
// the textured MCGIM beside the textured source mesh drawn from the same camera through the same engine.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "build.h"
#include "gpu_texture.h"
#include "png.h"
#include "renderer.h"
#include "texture.h"

namespace mcgim {
namespace {

int fail(const Error& e) {
  std::fprintf(stderr, "texture-demo: %s\n", e.message.c_str());
  return exitCode(e.code);
}

}  // namespace
}  // namespace mcgim

int main(int argc, char** argv) {
  using namespace mcgim;
  CLI::App app{"texture-demo: an MCGIM texture-mapped with implicit texture coordinates (Figure 10)"};
  std::string mesh_path = std::string(MCGIM_ASSETS_DIR) + "/spot.glb", output = "spot_textured.png", texture_out;
  size_t budget = 65536;
  int scale = 8, width = 1200, height = 600, supersample = 2;
  double yaw = 35, pitch = 15;
  std::string signal_name = "source";
  app.add_option("MESH", mesh_path, "textured mesh (glTF/GLB with a texture, or OBJ + material)")->capture_default_str();
  app.add_option("-o,--output", output, "output PNG: textured MCGIM (left) and textured source (right)")
      ->capture_default_str();
  app.add_option("--texture-out", texture_out, "also write the MCGIM's k× texture to this PNG");
  app.add_option("--budget", budget, "MCGIM sample budget")->capture_default_str();
  app.add_option("--scale", scale, "k: texels per sample spacing")->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--signal", signal_name, "source | checker | normals")->capture_default_str();
  app.add_option("--width", width, "image width (two panels)")->capture_default_str()->check(CLI::Range(2, 8192));
  app.add_option("--height", height, "image height")->capture_default_str()->check(CLI::Range(1, 8192));
  app.add_option("--supersample", supersample, "antialiasing: N×N samples a pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSupersample));
  app.add_option("--yaw", yaw, "camera yaw in degrees")->capture_default_str();
  app.add_option("--pitch", pitch, "camera pitch in degrees")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  auto signal = parseTextureSignal(signal_name);
  if (!signal) return fail(signal.error());
  auto mesh = loadMesh(mesh_path);
  if (!mesh) return fail(mesh.error());
  RgbaImage source_texture;
  if (auto t = loadSourceTexture(*mesh)) source_texture = std::move(*t);
  else if (*signal == TextureSignal::Source) return fail(t.error());
  BuildOptions build_options;
  build_options.pack.budget = budget;
  build_options.optimize.regularize_iterations = 10;  // evener texels at the seams (optimize.h)
  BuildReport report;
  auto image = build(*mesh, build_options, nullProgress(), &report);
  if (!image) return fail(image.error());
  TextureOptions texture_options;
  texture_options.scale = scale;
  texture_options.signal = *signal;
  TextureReport texture_report;
  auto texture = transferTexture(*image, *mesh, source_texture, texture_options, &texture_report);
  if (!texture) return fail(texture.error());
  std::printf("MCGIM %dx%d, %u charts; texture %dx%d (k = %d): %.2f s\n", image->width, image->height,
              image->chart_count, texture->width, texture->height, scale, texture_report.seconds);
  if (!texture_out.empty())
    if (auto s = writePng(RenderedImage{texture->width, texture->height, texture->rgba, {}}, texture_out); !s)
      return fail(s.error());

  auto engine = createEngine({});
  if (!engine) return fail(engine.error());
  Device& device = *(*engine)->device;
  auto gpu = uploadMcgim(device, *(*engine)->expand, *image);
  if (!gpu) return fail(gpu.error());
  if (auto s = expand(device, *(*engine)->expand, **gpu); !s) return fail(s.error());
  auto mcgim_texture = uploadTexture(device, *(*engine)->render, mcgimMipChain(*texture), TextureAddress::Clamp);
  if (!mcgim_texture) return fail(mcgim_texture.error());
  const int panel = width / 2;
  auto target = createRenderTarget(device, uint32_t(panel), uint32_t(height), uint32_t(supersample));
  if (!target) return fail(target.error());
  CameraOptions camera_options;
  camera_options.yaw_deg = yaw;
  camera_options.pitch_deg = pitch;
  Camera camera = frameBox((*gpu)->bounds, double(panel) / height, camera_options);
  auto left = renderToImage(device, *(*engine)->render, **target, texturedDrawInput(**gpu, **mcgim_texture, scale),
                            RenderMode::Texture, camera);
  if (!left) return fail(left.error());
  RenderedImage right = *left;
  if (*signal == TextureSignal::Source) {
    auto source = uploadTexturedMesh(device, *mesh);
    if (!source) return fail(source.error());
    auto source_gpu_texture =
        uploadTexture(device, *(*engine)->render, plainMipChain(source_texture), TextureAddress::Repeat);
    if (!source_gpu_texture) return fail(source_gpu_texture.error());
    auto r = renderToImage(device, *(*engine)->render, **target, texturedDrawInput(**source, **source_gpu_texture),
                           RenderMode::Texture, camera);
    if (!r) return fail(r.error());
    right = std::move(*r);
  }
  RenderedImage out;
  out.width = panel * 2;
  out.height = height;
  out.rgba.resize(size_t(out.width) * size_t(height) * 4);
  for (int y = 0; y < height; ++y)
    for (int half = 0; half < 2; ++half)
      std::copy_n(&(half ? right : *left).rgba[size_t(y) * size_t(panel) * 4], size_t(panel) * 4,
                  &out.rgba[(size_t(y) * size_t(out.width) + size_t(half * panel)) * 4]);
  if (auto s = writePng(out, output); !s) return fail(s.error());
  std::printf("rendered on %s: %s (left: MCGIM, implicit texture coordinates; right: source mesh, its UVs)\n",
              left->device.c_str(), output.c_str());
  return 0;
}
