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

// The options of texture-demo.
struct DemoArgs {
  std::string mesh_path = std::string(MCGIM_ASSETS_DIR) + "/spot.glb", output = "spot_textured.png", texture_out;
  size_t budget = 65536;
  int scale = 8, width = 1200, height = 600, supersample = 2;
  double yaw = 35, pitch = 15;
  std::string signal_name = "source";
};

// Declares the options of texture-demo on `app`, bound to `a`.
void addDemoOptions(CLI::App& app, DemoArgs& a) {
  app.add_option("MESH", a.mesh_path, "textured mesh (glTF/GLB with a texture, or OBJ + material)")
      ->capture_default_str();
  app.add_option("-o,--output", a.output, "output PNG: textured MCGIM (left) and textured source (right)")
      ->capture_default_str();
  app.add_option("--texture-out", a.texture_out, "also write the MCGIM's k× texture to this PNG");
  app.add_option("--budget", a.budget, "MCGIM sample budget")->capture_default_str();
  app.add_option("--scale", a.scale, "k: texels per sample spacing")->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--signal", a.signal_name, "source | checker | normals")->capture_default_str();
  app.add_option("--width", a.width, "image width (two panels)")->capture_default_str()->check(CLI::Range(2, 8192));
  app.add_option("--height", a.height, "image height")->capture_default_str()->check(CLI::Range(1, 8192));
  app.add_option("--supersample", a.supersample, "antialiasing: N×N samples a pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSupersample));
  app.add_option("--yaw", a.yaw, "camera yaw in degrees")->capture_default_str();
  app.add_option("--pitch", a.pitch, "camera pitch in degrees")->capture_default_str();
}

// A textured source mesh and its MCGIM with the k× texture transferred onto it.
struct TexturedMcgim {
  Mesh mesh;
  RgbaImage source_texture;  // empty when the mesh has none (signals other than Source)
  GeometryImage image;
  RgbaImage texture;
};

// The MCGIM of the mesh at MESH (the whole §4 pipeline at --budget) and its texture of `signal` (transferTexture
// at --scale); prints the sizes and writes --texture-out when given.
Result<TexturedMcgim> buildTextured(const DemoArgs& a, TextureSignal signal) {
  auto mesh = loadMesh(a.mesh_path);
  if (!mesh) return mesh.error();
  RgbaImage source_texture;
  if (auto t = loadSourceTexture(*mesh))
    source_texture = std::move(*t);
  else if (signal == TextureSignal::Source)
    return t.error();
  BuildOptions build_options;
  build_options.pack.budget = a.budget;
  build_options.optimize.regularize_iterations = 10;  // evener texels at the seams (optimize.h)
  BuildReport report;
  auto image = build(*mesh, build_options, nullProgress(), &report);
  if (!image) return image.error();
  TextureOptions texture_options;
  texture_options.scale = a.scale;
  texture_options.signal = signal;
  TextureReport texture_report;
  auto texture = transferTexture(*image, *mesh, source_texture, texture_options, &texture_report);
  if (!texture) return texture.error();
  std::printf("MCGIM %dx%d, %u charts; texture %dx%d (k = %d): %.2f s\n", image->width, image->height,
              image->chart_count, texture->width, texture->height, a.scale, texture_report.seconds);
  if (!a.texture_out.empty())
    if (auto s = writePng(*texture, a.texture_out); !s) return s.error();
  return TexturedMcgim{std::move(*mesh), std::move(source_texture), std::move(*image), std::move(*texture)};
}

// The two panels (--width / 2 × --height, --supersample) from one camera: the MCGIM with its texture (implicit
// texture coordinates), and the source mesh with its own texture and UVs (for the Source signal; else a copy of
// the first).
Result<std::pair<RenderedImage, RenderedImage>> renderPanels(Engine& engine, const TexturedMcgim& t, const DemoArgs& a,
                                                             TextureSignal signal) {
  Device& device = *engine.device;
  auto gpu = uploadMcgim(device, *engine.expand, t.image);
  if (!gpu) return gpu.error();
  if (auto s = expand(device, *engine.expand, **gpu); !s) return s.error();
  auto mcgim_texture = uploadTexture(device, *engine.render, mcgimMipChain(t.texture), TextureAddress::Clamp);
  if (!mcgim_texture) return mcgim_texture.error();
  const int panel = a.width / 2;
  auto target = createRenderTarget(device, uint32_t(panel), uint32_t(a.height), uint32_t(a.supersample));
  if (!target) return target.error();
  CameraOptions camera_options;
  camera_options.yaw_deg = a.yaw;
  camera_options.pitch_deg = a.pitch;
  Camera camera = frameBox((*gpu)->bounds, double(panel) / a.height, camera_options);
  auto left = renderToImage(device, *engine.render, **target, texturedDrawInput(**gpu, **mcgim_texture, a.scale),
                            RenderMode::Texture, camera);
  if (!left) return left.error();
  RenderedImage right = *left;
  if (signal == TextureSignal::Source) {
    auto source = uploadTexturedMesh(device, t.mesh);
    if (!source) return source.error();
    auto source_gpu_texture =
        uploadTexture(device, *engine.render, plainMipChain(t.source_texture), TextureAddress::Repeat);
    if (!source_gpu_texture) return source_gpu_texture.error();
    auto r = renderToImage(device, *engine.render, **target, texturedDrawInput(**source, **source_gpu_texture),
                           RenderMode::Texture, camera);
    if (!r) return r.error();
    right = std::move(*r);
  }
  return std::pair{std::move(*left), std::move(right)};
}

// `left` and `right`, each `panel` × `height`, side by side.
RenderedImage sideBySide(const RenderedImage& left, const RenderedImage& right, int panel, int height) {
  RenderedImage out;
  out.width = panel * 2;
  out.height = height;
  out.rgba.resize(size_t(out.width) * size_t(height) * 4);
  for (int y = 0; y < height; ++y)
    for (int half = 0; half < 2; ++half)
      std::copy_n(&(half ? right : left).rgba[size_t(y) * size_t(panel) * 4], size_t(panel) * 4,
                  &out.rgba[(size_t(y) * size_t(out.width) + size_t(half * panel)) * 4]);
  return out;
}

}  // namespace
}  // namespace mcgim

int main(int argc, char** argv) {
  using namespace mcgim;
  CLI::App app{"texture-demo: an MCGIM texture-mapped with implicit texture coordinates (Figure 10)"};
  DemoArgs a;
  addDemoOptions(app, a);
  CLI11_PARSE(app, argc, argv);

  auto signal = parseTextureSignal(a.signal_name);
  if (!signal) return fail(signal.error());
  auto textured = buildTextured(a, *signal);
  if (!textured) return fail(textured.error());
  auto engine = createEngine({});
  if (!engine) return fail(engine.error());
  auto panels = renderPanels(**engine, *textured, a, *signal);
  if (!panels) return fail(panels.error());
  const RenderedImage out = sideBySide(panels->first, panels->second, a.width / 2, a.height);
  if (auto s = writePng(out, a.output); !s) return fail(s.error());
  std::printf("rendered on %s: %s (left: MCGIM, implicit texture coordinates; right: source mesh, its UVs)\n",
              panels->first.device.c_str(), a.output.c_str());
  return 0;
}
