// Mesh holes smaller than the sampling resolves, closed before chartification.
//
// §4.4 keeps a mesh hole open only where a sample inside it stays undefined and a ring of defined samples runs
// around it. A boundary loop expected to get fewer than a few samples at the budget (less than about two sample
// spacings across) cannot hold that: zippered, it closes to a pinch, or the charts around it must be sampled
// more finely than the rest, which takes the budget from every other chart once such holes are everywhere
// (a scan with many small holes). Such holes are filled with new faces instead, and the image says how many
// (GeometryImage attribute "closed_holes": its boundary loops are the source's less these).
#pragma once

#include <cstddef>

#include "mesh.h"

namespace mcgim {

struct CloseHolesOptions {
  // A boundary loop closes when it is expected to get fewer samples than this at the budget (its length times
  // the sample density of the surface's area packed at kPredictedPackingEfficiency); 0 keeps every hole.
  double min_samples = 6;
  // A loop whose fill would be more than this fraction of its component's area stays open: it is the shape of
  // an open part (a patch, a hemisphere, a lone triangle), not a hole in it.
  double max_component_fraction = 0.1;
  // A loop whose fill is flatter than this isoperimetric quotient (4π·area / length², 1 for a circle) stays
  // open: a slit (the two sides of a cut edge) or a crack is not a hole to fill.
  double min_roundness = 0.05;
};

// The packing efficiency predicted before packing, for sample counts expected at a budget.
constexpr double kPredictedPackingEfficiency = 0.75;

struct ClosedHoles {
  // The input with the holes closed: its vertices and faces first, in order, then one vertex per loop of more
  // than three edges (the mean of its corners) and the fill (a triangle, or a fan from that vertex), wound so the
  // mesh stays consistently oriented and manifold. Corner uvs, when the input has them, are the loop corners'
  // and their mean. Empty when no hole closed.
  Mesh mesh;
  size_t holes = 0;        // loops closed
  size_t faces_added = 0;  // fill faces
  size_t kept_small = 0;   // loops expected below min_samples but kept (an open part's rim, a slit)
};

// The holes of `mesh` (manifold, `topology` its connectivity) too small for `budget` samples, closed. Pure and
// deterministic. A budget of 0 or min_samples of 0 closes nothing.
ClosedHoles closeSmallHoles(const Mesh& mesh, const Topology& topology, size_t budget,
                            const CloseHolesOptions& options = {});

}  // namespace mcgim
