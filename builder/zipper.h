// §4.5 Geometry image zippering: cut-nodes mapped to distinct boundary samples, discrete cut-paths snapped
// to the continuous cut-paths and unified by a greedy lock-step traversal, so the reconstruction is watertight.
#pragma once

#include <string>
#include <vector>

#include "sample.h"

namespace mcgim {

struct ZipperOptions {
  // Diagnostics (viewer, tests): when the self-check fails, return the image anyway with `failure` set
  // instead of the Budget error. Never for output files.
  bool keep_on_failure = false;
  // Each unified cluster at the cut-path point closest to its members' mean snapped position (beyond the
  // paper, more accurate); false: the paper's, one member's position. When the mean positions fail the
  // self-check, zipper retries with the paper's before reporting the failure.
  bool mean_positions = true;
  // Refuse (Budget, remedy Split) an image where a sample moved more than this many median sample spacings of
  // its chart: a cut-path matched to the wrong part of a boundary whose uv nearly touches itself. Legitimate
  // moves near cut-nodes stay within a few spacings; defects move samples by the size of the feature the uv
  // gap spans. The limit errs on the side of splitting. 0 turns the check off.
  double max_move_spacings = 8;
};

struct ZipperedImage {
  GeometryImage image;
  // Per sample: the smallest sample index of its unified cluster (itself when alone); kUndefinedChart where
  // undefined. Samples of one cluster hold bit-identical positions.
  std::vector<uint32_t> cluster;
  std::vector<uint8_t> on_mesh_boundary;  // per sample: lies on a mesh boundary (stays there when optimized)
  size_t cut_node_samples = 0, snapped_samples = 0, unified_samples = 0, unique_positions = 0;
  size_t repaired_samples = 0;        // samples enclosed by a unified run, joined to that cluster (see zipper.cpp)
  std::string failure;                // the self-check's complaint, only with ZipperOptions::keep_on_failure
  std::vector<uint32_t> bad_samples;  // with `failure`: one sample of each pinched welded vertex
};

// ErrorCode::Budget when a discrete chart is too coarse to zipper (the message suggests a larger budget).
// Zipper checks its own result: in the welded reconstruction (reconstruct.h) every vertex has one fan, open
// only on the mesh boundary, and the components, genus and boundary loops equal the mesh's
// (measureWatertightness); an image failing that is an error, never returned cracked. No sample moves more
// than ZipperOptions::max_move_spacings median sample spacings of its chart. Budget errors name the charts at fault
// (Error::charts) and the remedy: Enlarge (too coarse: pinched, several loops, a hole closed) or Split (the far moves).
Result<ZipperedImage> zipper(const Mesh& mesh, const Topology& topology, const Charts& charts,
                             const SampledImage& sampled, const ZipperOptions& options = {},
                             Progress& progress = nullProgress());

}  // namespace mcgim
