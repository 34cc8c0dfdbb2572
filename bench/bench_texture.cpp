// Texture transfer (builder/texture.h, Figure 10) on spot: the MCGIM built once at 20K/64K samples (16K is too few for
// spot) (outside the timing), then the k× texture (source signal, k = 4/8) and its coverage-weighted mip chain.
// Counters: texels of level 0, inside texels, and texels per second.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "build.h"
#include "texture.h"

namespace mcgim {
namespace {

struct Spot {
  Mesh mesh;
  RgbaImage source_texture;
  GeometryImage image;
  std::string error;
};

const Spot& spot(size_t budget) {
  static std::map<size_t, std::unique_ptr<Spot>> cache;
  auto& slot = cache[budget];
  if (slot) return *slot;
  slot = std::make_unique<Spot>();
  Spot& s = *slot;
  auto mesh = loadMesh(std::string(MCGIM_ASSETS_DIR) + "/spot.glb");
  if (!mesh) return s.error = mesh.error().message, s;
  s.mesh = std::move(*mesh);
  auto tex = loadSourceTexture(s.mesh);
  if (!tex) return s.error = tex.error().message, s;
  s.source_texture = std::move(*tex);
  BuildOptions o;
  o.pack.budget = budget;
  auto image = build(s.mesh, o);
  if (!image) return s.error = image.error().message, s;
  s.image = std::move(*image);
  return s;
}

void BM_TransferTexture(benchmark::State& state) {
  const Spot& s = spot(size_t(state.range(0)));
  if (!s.error.empty()) return state.SkipWithError(s.error.c_str());
  TextureOptions o;
  o.scale = int(state.range(1));
  TextureReport report;
  size_t texels = 0;
  for (auto _ : state) {
    auto t = transferTexture(s.image, s.mesh, s.source_texture, o, &report);
    if (!t) return state.SkipWithError(t.error().message.c_str());
    texels = t->size();
    benchmark::DoNotOptimize(t->rgba.data());
  }
  state.counters["texels"] = double(texels);
  state.counters["inside"] = double(report.inside_texels);
  state.counters["texels/s"] = benchmark::Counter(double(texels), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_TransferTexture)
    ->Args({20000, 8})
    ->Args({65536, 4})
    ->Args({65536, 8})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MipChain(benchmark::State& state) {
  const Spot& s = spot(65536);
  if (!s.error.empty()) return state.SkipWithError(s.error.c_str());
  auto t = transferTexture(s.image, s.mesh, s.source_texture, TextureOptions{});
  if (!t) return state.SkipWithError(t.error().message.c_str());
  for (auto _ : state) benchmark::DoNotOptimize(mcgimMipChain(*t).size());
  state.counters["texels"] = double(t->size());
}
BENCHMARK(BM_MipChain)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace mcgim
