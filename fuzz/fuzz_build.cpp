// libFuzzer harness for the whole builder on tiny fuzzed meshes: the bytes are read as up to 64 vertices
// (3 bytes each, on a coarse lattice so coincidences happen) and faces (3 bytes each, indices mod the vertex
// count). The property: build() either returns an Error with a one-line message, or an MCGIM without NaN
// in its defined samples that is watertight against the cleaned input.
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "build.h"
#include "reconstruct.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 4) return 0;
  size_t nv = 3 + data[0] % 62;
  if (size < 1 + 3 * nv + 3) return 0;
  mcgim::Mesh mesh;
  mesh.source = "fuzz";
  for (size_t i = 0; i < nv; ++i)
    mesh.positions.push_back({double(data[1 + 3 * i] % 16), double(data[2 + 3 * i] % 16), double(data[3 + 3 * i] % 16)});
  for (size_t o = 1 + 3 * nv; o + 3 <= size && mesh.faces.size() < 128; o += 3)
    mesh.faces.push_back({uint32_t(data[o] % nv), uint32_t(data[o + 1] % nv), uint32_t(data[o + 2] % nv)});
  mesh = mcgim::cleanMesh(std::move(mesh));
  if (mesh.faces.empty()) return 0;
  mcgim::BuildOptions options;
  options.chartify.charts = 1 + data[0] % 4;
  options.pack.budget = 4096;
  options.optimize_enabled = (data[0] & 1) != 0;
  options.optimize.outer_iterations = 1;
  auto image = mcgim::build(mesh, options);
  if (!image) {
    if (image.error().message.empty() || image.error().message.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  for (size_t i = 0; i < image->size(); ++i)
    if (image->defined(i))
      for (float c : image->position[i])
        if (!std::isfinite(c)) std::abort();
  if (!mcgim::measureWatertightness(*image, mcgim::measureMesh(mesh)).watertight) std::abort();
  return 0;
}
