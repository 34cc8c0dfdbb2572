// Chart growth after §4.3's walk (beyond Sander et al. 2003): each chart takes more scale while its footprint
// still fits the free space around it and the atlas's L2 stretch efficiency as packed stays near its own.
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "pack.h"

namespace mcgim {

std::vector<ChartStretch> chartStretch(const Atlas& atlas) {
  std::vector<ChartStretch> s(atlas.charts.size());
  for (size_t c = 0; c < s.size(); ++c)
    s[c] = {atlas.charts[c].surface_area, atlas.charts[c].uv_area, atlas.charts[c].l2_stretch};
  return s;
}

double stretchEfficiency(const std::vector<ChartStretch>& charts, const std::vector<double>& multipliers) {
  double area = 0, weighted = 0, uv = 0;
  for (size_t c = 0; c < charts.size(); ++c) {
    const ChartStretch& k = charts[c];
    if (!(k.uv_area > 0) || !std::isfinite(k.l2)) continue;
    const double m = c < multipliers.size() ? multipliers[c] : 1.0;
    area += k.surface_area;
    weighted += k.surface_area * k.surface_area * k.l2 * k.l2 / k.uv_area / (m * m);
    uv += k.uv_area * m * m;
  }
  return weighted > 0 && uv > 0 ? area * area / (weighted * uv) : 0;
}

namespace {

// The mean position of a footprint's defined samples, in its raster's coordinates (raster sample (0,0) at 0).
Vec2 centroid(const Footprint& f) {
  double x = 0, y = 0;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i)
      if (f.mask[size_t(j) * f.width + i]) x += i + f.x0, y += j + f.y0;
  return Vec2{x / double(f.defined), y / double(f.defined)};
}

// A w×h layout's chart map (layoutChartMap) while its charts grow.
struct GrowMap {
  int w = 0, h = 0, g = 0;
  std::vector<uint32_t> map;

  // Whether f with raster sample (0,0) at (px, py) lies inside and `g` samples (Chebyshev) clear of other charts.
  bool clear(const Footprint& f, int px, int py, uint32_t self) const {
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        if (!f.mask[size_t(j) * f.width + i]) continue;
        const int x = px + f.x0 + i, y = py + f.y0 + j;
        if (x < 0 || y < 0 || x >= w || y >= h) return false;
        for (int dy = std::max(-g, -y); dy <= std::min(g, h - 1 - y); ++dy)
          for (int dx = std::max(-g, -x); dx <= std::min(g, w - 1 - x); ++dx) {
            const uint32_t o = map[size_t(y + dy) * w + size_t(x + dx)];
            if (o != kNoPackedChart && o != self) return false;
          }
      }
    return true;
  }

  // Sets the samples f covers, with raster sample (0,0) at (px, py), to `chart`.
  void paint(const Footprint& f, int px, int py, uint32_t chart) {
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i)
        if (f.mask[size_t(j) * f.width + i]) map[size_t(py + f.y0 + j) * w + size_t(px + f.x0 + i)] = chart;
  }
};

// The place for f nearest (bx, by) where it is clear of the other charts: shifts by at most `window` samples,
// nearest ring first, then row by row; nullopt when none is clear.
std::optional<std::pair<int, int>> findPlace(const GrowMap& map, const Footprint& f, int bx, int by, int window,
                                             uint32_t self) {
  for (int r = 0; r <= window; ++r)
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if (std::max(std::abs(dx), std::abs(dy)) == r && map.clear(f, bx + dx, by + dy, self))
          return std::pair{bx + dx, by + dy};
  return std::nullopt;
}

// The chart to grow next: the smallest multiplier among those not done, ties to more placed samples, then the
// lower index; done.size() when every chart is done.
size_t nextChart(const std::vector<uint8_t>& done, const std::vector<double>& multiplier,
                 const std::vector<Footprint>& placed) {
  const size_t n = done.size();
  size_t c = n;
  for (size_t i = 0; i < n; ++i)
    if (!done[i] && (c == n || multiplier[i] < multiplier[c] ||
                     (multiplier[i] == multiplier[c] && placed[i].defined > placed[c].defined)))
      c = i;
  return c;
}

}  // namespace

void growCharts(Layout& layout, const FootprintFn& footprint, const std::vector<ChartStretch>& stretch,
                const PackOptions& options) {
  const size_t n = layout.placements.size();
  const int w = layout.width, h = layout.height, g = layout.gutter;
  std::vector<double> multiplier(n, 1.0);
  for (size_t c = 0; c < n; ++c)
    if (layout.scale > 0 && layout.placements[c].scale > 0) multiplier[c] = layout.placements[c].scale / layout.scale;
  const double start_efficiency = stretchEfficiency(stretch, multiplier);
  layout.walk_defined_samples = layout.defined_samples;
  layout.walk_packing_efficiency = layout.packing_efficiency;
  layout.stretch_efficiency = start_efficiency;
  layout.grown_charts = 0;
  layout.grow_steps = 0;
  if (!options.grow_charts || n == 0 || stretch.size() != n || !(options.grow_step > 0) || w < 1 || h < 1) return;
  const double floor_efficiency = start_efficiency - std::max(0.0, options.grow_stretch_loss);
  std::vector<Footprint> placed(n);
  for (size_t c = 0; c < n; ++c) {
    const ChartPlacement& p = layout.placements[c];
    placed[c] = footprint(c, p.scale > 0 ? p.scale : layout.scale, p.orientation);
  }
  GrowMap map{w, h, g, layoutChartMap(layout, placed)};
  std::vector<uint8_t> done(n, 0), grew(n, 0);
  for (size_t c = 0; c < n; ++c) done[c] = placed[c].defined == 0;
  for (size_t c; (c = nextChart(done, multiplier, placed)) != n;) {
    ChartPlacement& p = layout.placements[c];
    std::vector<double> trial = multiplier;
    trial[c] *= 1 + options.grow_step;
    if (stretchEfficiency(stretch, trial) < floor_efficiency) {
      done[c] = 1;
      continue;
    }
    const double scale = layout.scale * trial[c];
    Footprint f = footprint(c, scale, p.orientation);
    if (f.defined < placed[c].defined) {
      done[c] = 1;
      continue;
    }
    const Vec2 was = centroid(placed[c]) + Vec2{double(p.x), double(p.y)}, now = centroid(f);
    const int bx = int(std::lround(was.x - now.x)), by = int(std::lround(was.y - now.y));
    const std::optional<std::pair<int, int>> place = findPlace(map, f, bx, by, options.grow_window, uint32_t(c));
    if (!place) {
      done[c] = 1;
      continue;
    }
    map.paint(placed[c], p.x, p.y, kNoPackedChart);
    map.paint(f, place->first, place->second, uint32_t(c));
    layout.defined_samples += f.defined - placed[c].defined;
    placed[c] = std::move(f);
    p.x = place->first;
    p.y = place->second;
    p.scale = scale;
    multiplier = std::move(trial);
    grew[c] = 1;
    ++layout.grow_steps;
  }
  layout.grown_charts = size_t(std::count(grew.begin(), grew.end(), uint8_t(1)));
  layout.packing_efficiency = double(layout.defined_samples) / (double(w) * double(h));
  layout.stretch_efficiency = stretchEfficiency(stretch, multiplier);
}

}  // namespace mcgim
