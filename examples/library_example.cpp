// The library in one function: load a mesh, build its MCGIM, write it, render it. The README quotes main().
#include <mcgim/build.h>
#include <mcgim/mcgim_file.h>
#include <mcgim/renderer.h>

#include <cstdio>

using namespace mcgim;

int main(int argc, char** argv) {
  if (argc != 4) return std::fprintf(stderr, "usage: library_example MESH OUT.exr OUT.png\n"), 2;
  Result<Mesh> mesh = loadMesh(argv[1]);
  if (!mesh) return std::fprintf(stderr, "%s\n", mesh.error().message.c_str()), exitCode(mesh.error().code);
  BuildOptions options;
  options.pack.budget = 16384;  // samples: width × height of the geometry image at most
  BuildReport report;
  Result<GeometryImage> image = build(*mesh, options, nullProgress(), &report);
  if (!image) return std::fprintf(stderr, "%s\n", image.error().message.c_str()), exitCode(image.error().code);
  std::printf("%dx%d, packing %.1f%%, stretch %.1f%%\n", image->width, image->height, 100 * report.packing_efficiency,
              100 * report.stretch_efficiency);
  if (Status s = writeMcgim(*image, argv[2]); !s) return std::fprintf(stderr, "%s\n", s.error().message.c_str()), 1;
  Result<RenderedImage> picture = renderOffscreen(*image, RenderOptions{});
  if (!picture) return std::fprintf(stderr, "%s\n", picture.error().message.c_str()), 1;
  return writePng(*picture, argv[3]) ? 0 : 1;
}
