// §4.2 Chart parametrization: each chart flattened with minimal L2 geometric stretch (Sander et al. 2001),
// boundary free, injective; charts scaled relative to each other by their stretch (Sander et al. 2002).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "chartify.h"

namespace mcgim {

struct ParametrizeOptions {
  int max_iterations = 100;      // stretch-optimization sweeps per hierarchy level
  double tolerance = 1e-6;       // relative stretch decrease at which a level stops
  bool relative_scaling = true;  // scale charts by sqrt(L2) (Sander et al. 2002)
  // The optimizer is a projected Newton method, so max_iterations counts Newton steps per chart and tolerance
  // is the relative energy decrease per step below which a chart stops. Charts run in parallel (parallel.h).
  bool lscm_start = true;  // start from free-boundary LSCM when it is injective, else from Tutte (mean value)
  // Each chart's uv rotated so its minimum-area bounding rectangle is axis-aligned: packing's orientations
  // (k·360°/16, §4.3) then include the chart's tightest boxes. Stretch is rotation-invariant.
  bool align_bounding_box = true;
};

struct ChartParam {
  std::vector<uint32_t> vertices;  // mesh vertex id of each local vertex
  std::vector<Face> faces;         // local vertex indices; the i-th entry is mesh face Chart::faces[i]
  std::vector<Vec2> uv;            // per local vertex; counter-clockwise where the surface is
  double l2_stretch = 0;    // area-weighted RMS of per-triangle L2 stretch, domain scaled to the chart's surface area
  double linf_stretch = 0;  // max per-triangle L∞ stretch (same scaling)
  double uv_area = 0;       // area in the final (relatively scaled) uv
  double surface_area = 0;
  bool repaired = false;
  int iterations = 0;  // Newton steps taken
  bool started_from_lscm = false;
  bool capped = false;     // a step was shortened to keep the boundary from self-intersecting (counted as a repair)
  bool fell_back = false;  // the optimized map was not injective; the bijective start was kept (a repair)
  double start_l2_stretch = 0;  // L2 stretch of the start map (chart-normalized)
};

// All charts' uv share one unit: a uv length of 1 is about one surface length unit, up to the relative scale.
struct Atlas {
  std::vector<ChartParam> charts;  // indexed like Charts::charts
  double stretch_efficiency = 0;   // 1 / L2², L2 over the whole atlas after scaling the domain to the surface area
  size_t flipped_triangles = 0;
  size_t boundary_overlaps = 0;
  size_t repairs = 0;
  double l2_stretch = 0;    // the L2 of stretch_efficiency
  double linf_stretch = 0;  // max per-triangle L∞ stretch over the atlas (same scaling)
};

// parametrizeChart's maps of earlier parametrize calls on one mesh with the same options, keyed by the
// chart's faces (the only input it reads): a chart met again, e.g. one that build's splitting of other charts
// left as it was, is not flattened again. The atlas is the same with or without the cache.
struct ParamCache {
  std::map<std::vector<uint32_t>, ChartParam> maps;
  size_t hits = 0, misses = 0;
};

Atlas parametrize(const Mesh& mesh, const Charts& charts, const ParametrizeOptions& options = {},
                  Progress& progress = nullProgress(), ParamCache* cache = nullptr);

struct StretchMetrics {
  double l2 = 0, linf = 0, efficiency = 0;
  size_t flipped = 0;
};
// L2 / L∞ stretch of a set of triangles with uv, the uv domain scaled to the surface's total area.
StretchMetrics measureStretch(const std::vector<Vec3>& positions, const std::vector<Vec2>& uv,
                              const std::vector<Face>& faces);

// Injectivity check of one chart's uv (faces index uv): the number of boundary edge pairs that touch or cross
// (found with a uniform grid over the boundary edges), plus the vertices whose uv angle sum exceeds 2π on the
// boundary or differs from 2π inside (a fold or a multiple cover). 0 with no flipped triangle means injective.
size_t countBoundaryOverlaps(const std::vector<Vec2>& uv, const std::vector<Face>& faces);

// The atlas's stretch figures recomputed from its uv (flips, overlaps, L2, efficiency), as tests check them.
struct AtlasMetrics {
  double l2 = 0, linf = 0, efficiency = 0;
  size_t flipped = 0, boundary_overlaps = 0, repairs = 0;
};
AtlasMetrics measureAtlas(const Mesh& mesh, const Atlas& atlas);

}  // namespace mcgim
