// §4.3 Chart packing (Sander, Wood, Gortler, Snyder, Hoppe 2003), extending the "Tetris" packing of
// Lévy, Petitjean, Ray, Maillot 2002: 16 orientations per chart, an arbitrary rectangle under a sample
// budget, and the chart scale walked down in 1% steps from 100% packing efficiency until a packing fits.
//
// Search: every scale of the 1% walk is rasterized (all charts × orientations, in parallel) and tested in
// turn; a scale is rejected without packing when an area bound proves no rectangle can hold it (each chart
// dilated by [0,g]² is disjoint from the others and lies in (W+g)×(H+g)). Otherwise every width is packed
// at its tallest allowed height and the rectangle cropped to the charts; a Tetris run stops as soon as the
// charts left exceed the free space above its horizon. Only at the scale that fits are lower heights tried
// as well (refine_heights), to find a smaller rectangle: a lower height can change the greedy choices, and
// one that fits where the tallest does not is not searched for at the scales that fail. That refined sweep
// also lets a small chart with no place on the horizon or in a gap go anywhere clear (placeAnywhere): too
// slow for every scale of the walk, it shrinks the rectangle at the one that fits.
//
// The stage's modules: pack_tetris.cpp (one Tetris run), pack_rectangle.cpp (the rectangle sweep),
// pack_walk.cpp (the scale walk), pack_grow.cpp (chart growth), pack_layout.cpp (the chart map and its PNG).
#include "pack.h"

#include <cmath>
#include <string>

#include "pack_detail.h"
#include "parallel.h"

namespace mcgim::detail {

Status checkOptions(const PackOptions& o) {
  if (o.budget < 1) return makeError(ErrorCode::BadUsage, "pack: budget must be at least 1 sample");
  if (!(o.max_aspect > 1)) return makeError(ErrorCode::BadUsage, "pack: max_aspect must exceed 1");
  if (o.orientations < 1) return makeError(ErrorCode::BadUsage, "pack: orientations must be at least 1");
  if (o.gutter < 0) return makeError(ErrorCode::BadUsage, "pack: gutter must be non-negative");
  if (!(o.scale_step > 0 && o.scale_step < 1))
    return makeError(ErrorCode::BadUsage, "pack: scale_step must be in (0,1)");
  if (o.grow_charts && !(o.grow_step > 0 && o.grow_step < 1))
    return makeError(ErrorCode::BadUsage, "pack: grow_step must be in (0,1)");
  if (o.grow_window < 0 || !(o.grow_stretch_loss >= 0))
    return makeError(ErrorCode::BadUsage, "pack: grow_window and grow_stretch_loss must be non-negative");
  return okStatus();
}

Footprint rasterFootprint(const Mesh& mesh, const Chart& chart, const ChartParam& param, const UvEdges& edges,
                          double scale, int k, int K) {
  ChartRaster r = rasterizeChart(mesh, chart, param, scale, k, K, edges);
  std::vector<uint8_t> defined(r.kind.size());
  for (size_t i = 0; i < r.kind.size(); ++i) defined[i] = r.kind[i] != SampleKind::Undefined;
  return makeFootprint(r.width, r.height, defined);
}

}  // namespace mcgim::detail

namespace mcgim {

Result<Layout> pack(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const PackOptions& options,
                    Progress& progress) {
  if (atlas.charts.size() != charts.charts.size())
    return makeError(ErrorCode::BadInput, "pack: atlas and charts disagree on the chart count");
  const std::vector<double>& m = options.chart_scale;
  if (!m.empty() && m.size() != charts.charts.size())
    return makeError(ErrorCode::BadUsage, "pack: chart_scale has " + std::to_string(m.size()) + " multipliers for " +
                                              std::to_string(charts.charts.size()) + " charts");
  for (double x : m)
    if (!(x > 0) || !std::isfinite(x)) return makeError(ErrorCode::BadUsage, "pack: chart_scale must be positive");
  const size_t n = charts.charts.size();
  // Refused at once: more charts than any rectangle under the budget can hold. A chart has at least 3 defined
  // samples (a discrete boundary loop, §4.5), so with its gutter it covers at least (1+g)(3+g) cells of the
  // (W+g)×(H+g) padded rectangle (see the packer's area bound), and W+H < 2.5·sqrt(budget) at aspect < 4.
  if (Status st = detail::checkOptions(options); !st) return st.error();
  const double g = options.gutter;
  const double per_chart = (1 + g) * (3 + g);
  const double room = double(options.budget) + 2.5 * g * std::sqrt(double(options.budget)) + g * g;
  if (double(n) * per_chart > room) {
    const size_t need = size_t(std::ceil(double(n) * per_chart));
    return makeError(ErrorCode::Budget,
                     "pack: " + std::to_string(n) + " charts need more than " + std::to_string(need) +
                         " samples (each at least 3 and its gutter), more than the budget of " +
                         std::to_string(options.budget) +
                         " holds; use fewer charts (a mesh has one per connected component at least)",
                     {}, Error::Remedy::Final);
  }
  auto multiplier = [&](size_t c) { return m.empty() ? 1.0 : m[c]; };
  double uv_area = 0;
  for (size_t c = 0; c < n; ++c) {
    const ChartParam& p = atlas.charts[c];
    double a = p.uv_area;
    if (!(a > 0)) {
      a = 0;
      for (const Face& f : p.faces) a += 0.5 * std::abs(cross(p.uv[f[1]] - p.uv[f[0]], p.uv[f[2]] - p.uv[f[0]]));
    }
    uv_area += a * multiplier(c) * multiplier(c);
  }
  const int K = options.orientations;
  std::vector<UvEdges> edges(n);
  parallelFor(n, [&](size_t c) { edges[c] = chartBoundaryEdges(atlas.charts[c]); });
  FootprintFn at_scale = [&](size_t c, double scale, int k) {
    return detail::rasterFootprint(mesh, charts.charts[c], atlas.charts[c], edges[c], scale, k, K);
  };
  FootprintFn fn = [&](size_t c, double scale, int k) { return at_scale(c, scale * multiplier(c), k); };
  Result<Layout> layout = packFootprints(charts.charts.size(), uv_area, fn, options, progress);
  if (layout) {
    for (size_t c = 0; c < layout->placements.size(); ++c) layout->placements[c].scale = layout->scale * multiplier(c);
    growCharts(*layout, at_scale, chartStretch(atlas), options);
  }
  return layout;
}

}  // namespace mcgim
