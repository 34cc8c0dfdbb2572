// Surface metrics on the horse (97K faces): BVH build, and compareSurfaces against itself with 1M
// area-uniform samples each way.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "bvh.h"
#include "metrics.h"
#include "parallel.h"

namespace {

const mcgim::Mesh& horse() {
  static mcgim::Mesh mesh = [] {
    auto m = mcgim::loadMesh(std::string(MCGIM_ASSETS_DIR) + "/horse.ply");
    if (!m) {
      std::fprintf(stderr, "%s\n", m.error().message.c_str());
      std::exit(1);
    }
    return std::move(m).value();
  }();
  return mesh;
}

void BM_BvhBuildHorse(benchmark::State& state) {
  const mcgim::Mesh& m = horse();
  for (auto _ : state) benchmark::DoNotOptimize(mcgim::buildBvh(m.positions, m.faces));
}
BENCHMARK(BM_BvhBuildHorse)->Unit(benchmark::kMillisecond);

void BM_CompareHorseWithItself1M(benchmark::State& state) {
  const mcgim::Mesh& m = horse();
  mcgim::CompareOptions o;
  o.samples = size_t(state.range(0));
  for (auto _ : state) {
    mcgim::DistanceReport r = mcgim::compareSurfaces(m, {}, m, {}, o);
    benchmark::DoNotOptimize(r.geometry_psnr);
  }
  state.counters["queries_per_s"] =
      benchmark::Counter(double(2 * o.samples) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CompareHorseWithItself1M)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

// The horse with its vertices moved along their normals by up to 1e-4 of its diagonal: queries from the
// horse no longer land exactly on this surface.
mcgim::Mesh movedHorse() {
  const mcgim::Mesh& m = horse();
  mcgim::Mesh moved = m;
  std::vector<mcgim::Vec3> n = mcgim::vertexNormals(m);
  double diag = mcgim::measureMesh(m).bbox.diagonal();
  for (size_t v = 0; v < moved.positions.size(); ++v)
    moved.positions[v] += n[v] * (1e-4 * diag * double(int(v % 7) - 3) / 3.0);
  return moved;
}

void BM_CompareHorseWithMovedCopy1M(benchmark::State& state) {
  const mcgim::Mesh& m = horse();
  const mcgim::Mesh moved = movedHorse();
  mcgim::CompareOptions o;
  for (auto _ : state) {
    mcgim::DistanceReport r = mcgim::compareSurfaces(m, {}, moved, {}, o);
    benchmark::DoNotOptimize(r.geometry_psnr);
  }
}
BENCHMARK(BM_CompareHorseWithMovedCopy1M)->Unit(benchmark::kMillisecond)->UseRealTime();

// 500K area-uniform points of the horse against a copy moved along its normals (as §4.6 projects its
// reference points onto the moving MCGIM), queried in sampling order (the faces' file order, which jumps
// across the model) and in mortonOrder. Same tree, same queries; compare the two times.
std::vector<mcgim::Vec3> horsePoints(bool morton) {
  const mcgim::Mesh& m = horse();
  mcgim::AreaTable t = mcgim::areaTable(m);
  std::vector<mcgim::Vec3> p;
  for (const mcgim::SurfacePoint& sp : mcgim::sampleSurface(m, t, 500000, 7))
    p.push_back(mcgim::surfacePosition(m, sp));
  if (!morton) return p;
  std::vector<mcgim::Vec3> sorted;
  for (uint32_t i : mcgim::mortonOrder(p)) sorted.push_back(p[i]);
  return sorted;
}
void BM_ClosestPointsHorse500K(benchmark::State& state) {
  const mcgim::Mesh moved = movedHorse();
  mcgim::Bvh bvh = mcgim::buildBvh(moved.positions, moved.faces);
  const std::vector<mcgim::Vec3> points = horsePoints(state.range(0) != 0);
  const mcgim::ThreadLimit one_thread(1);
  for (auto _ : state) benchmark::DoNotOptimize(mcgim::closestPoints(bvh, points));
  state.counters["queries_per_s"] =
      benchmark::Counter(double(points.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosestPointsHorse500K)->ArgName("morton")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
