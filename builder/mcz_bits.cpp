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

}  // namespace

BitsReport chooseBits(const Mesh& reference, const GeometryImage& image, const BitsOptions& options) {
  BitsReport report;
  const std::vector<Vec3> normals = vertexNormals(reference);
  report.unquantized_psnr = geometryPsnr(reference, normals, image, options.samples);
  const double floor = report.unquantized_psnr - options.max_loss_db;
  int lo = std::clamp(options.min_bits, 1, kMaxQuantizationBits);
  int hi = std::clamp(options.max_bits, lo, kMaxQuantizationBits);
  report.bits = hi;
  while (lo <= hi) {
    const int mid = lo + (hi - lo) / 2;
    const double psnr = geometryPsnr(reference, normals, quantizePositions(image, quantizationFor(image, mid)), options.samples);
    report.tried.push_back({mid, psnr});
    if (psnr >= floor) {
      report.bits = mid;
      hi = mid - 1;
    } else {
      lo = mid + 1;
    }
  }
  std::sort(report.tried.begin(), report.tried.end(), [](const BitsTry& a, const BitsTry& b) { return a.bits < b.bits; });
  return report;
}

}  // namespace mcgim
