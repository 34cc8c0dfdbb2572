// The quantization of a .mcz file chosen for accuracy: the fewest bits per coordinate whose geometry PSNR
// against the source mesh is at most `max_loss_db` below the unquantized MCGIM's (metrics.h definitions) and
// that keep the reconstruction's topology (distinct samples closer than a step may share a code and weld).
#pragma once

#include <vector>

#include "geometry_image.h"
#include "mesh.h"

namespace mcgim {

struct BitsOptions {
  double max_loss_db = 0.5;         // geometry PSNR the quantization may cost, in dB (> 0)
  size_t samples = 1000000;         // area-uniform samples per surface of each PSNR measurement
  int min_bits = 6, max_bits = 20;  // the range searched, within 1..kMaxQuantizationBits
};

struct BitsTry {
  int bits = 0;
  double geometry_psnr = 0;  // of the image quantized at `bits`, against the source
  bool topology_kept = false;
};

struct BitsReport {
  int bits = 0;  // the choice (max_bits when no bits in the range keep within the loss)
  double unquantized_psnr = 0;
  std::vector<BitsTry> tried;  // in increasing bits
};

// Binary search over [min_bits, max_bits] for the PSNR (it grows with the bits): about log2 of the range
// measurements, each compareSurfaces of `image` quantized (quantizePositions) against `reference`; then the
// first bits from there up whose quantization keeps the topology.
BitsReport chooseBits(const Mesh& reference, const GeometryImage& image, const BitsOptions& options = {});

// Empty when `quantized` (the same grid as `original`, other positions) reconstructs, welded, with the
// original's components, genus, boundary loops and non-manifold edges and vertices (reconstruct.h's
// watertightness test with the original as the reference); else what changed.
std::string topologyChange(const GeometryImage& original, const GeometryImage& quantized);

}  // namespace mcgim
