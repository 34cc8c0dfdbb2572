#include "mcz_bits.h"

#include <algorithm>

#include "mcz.h"
#include "metrics.h"
#include "reconstruct.h"

namespace mcgim {

namespace {

double geometryPsnr(const Mesh& reference, const std::vector<Vec3>& reference_normals, const GeometryImage& image,
                    size_t samples) {
  std::vector<uint32_t> vertex_sample;
  const Mesh approx = reconstructionMesh(image, /*weld=*/false, &vertex_sample);
  CompareOptions options;
  options.samples = samples;
  return compareSurfaces(reference, reference_normals, approx, vertexSampleNormals(image, vertex_sample), options)
      .geometry_psnr;
}

// topologyChange against the welded statistics of the unquantized image.
std::string topologyChangeFrom(const MeshStats& a, const GeometryImage& quantized) {
  const MeshStats b = measureWatertightness(quantized, a).stats;
  auto differs = [](const char* what, long x, long y) {
    return std::string(what) + " " + std::to_string(y) + " (unquantized " + std::to_string(x) + ")";
  };
  if (b.nonmanifold_edges != a.nonmanifold_edges)
    return differs("non-manifold edges", long(a.nonmanifold_edges), long(b.nonmanifold_edges));
  if (b.nonmanifold_vertices != a.nonmanifold_vertices)
    return differs("non-manifold vertices", long(a.nonmanifold_vertices), long(b.nonmanifold_vertices));
  if (b.components != a.components) return differs("components", long(a.components), long(b.components));
  if (b.genus != a.genus) return differs("genus", a.genus, b.genus);
  if (b.boundary_loops != a.boundary_loops)
    return differs("boundary loops", long(a.boundary_loops), long(b.boundary_loops));
  return {};
}

MeshStats weldedStats(const GeometryImage& image) { return measureWatertightness(image, MeshStats{}).stats; }

}  // namespace

std::string topologyChange(const GeometryImage& original, const GeometryImage& quantized) {
  return topologyChangeFrom(weldedStats(original), quantized);
}

BitsReport chooseBits(const Mesh& reference, const GeometryImage& image, const BitsOptions& options) {
  BitsReport report;
  const std::vector<Vec3> normals = vertexNormals(reference);
  report.unquantized_psnr = geometryPsnr(reference, normals, image, options.samples);
  const double floor = report.unquantized_psnr - options.max_loss_db;
  int lo = std::clamp(options.min_bits, 1, kMaxQuantizationBits);
  int hi = std::clamp(options.max_bits, lo, kMaxQuantizationBits);
  report.bits = hi;
  const MeshStats unquantized = weldedStats(image);
  auto measure = [&](int bits) {
    const GeometryImage q = quantizePositions(image, quantizationFor(image, bits));
    report.tried.push_back(
        {bits, geometryPsnr(reference, normals, q, options.samples), topologyChangeFrom(unquantized, q).empty()});
    return report.tried.back();
  };
  while (lo <= hi) {
    const int mid = lo + (hi - lo) / 2;
    if (measure(mid).geometry_psnr >= floor) {
      report.bits = mid;
      hi = mid - 1;
    } else {
      lo = mid + 1;
    }
  }
  const int top = std::clamp(options.max_bits, 1, kMaxQuantizationBits);
  for (;;) {
    auto it =
        std::find_if(report.tried.begin(), report.tried.end(), [&](const BitsTry& t) { return t.bits == report.bits; });
    const bool kept = it != report.tried.end() ? it->topology_kept : measure(report.bits).topology_kept;
    if (kept || report.bits >= top) break;
    ++report.bits;
  }
  std::sort(report.tried.begin(), report.tried.end(),
            [](const BitsTry& a, const BitsTry& b) { return a.bits < b.bits; });
  return report;
}

}  // namespace mcgim
