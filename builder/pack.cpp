// §4.3 Chart packing (Sander, Wood, Gortler, Snyder, Hoppe 2003), extending the "Tetris" packing of
// Lévy, Petitjean, Ray, Maillot 2002: 16 orientations per chart, an arbitrary rectangle under a sample
// budget, and the chart scale walked down in 1% steps from 100% packing efficiency until a packing fits.
//
// Coordinates of the packer: the image is padded by the gutter g on every side (padded = image + g), so a
// chart's footprint dilated by g (box radius g) may hang over the image border but its defined samples
// may not. The horizon holds, per padded column, one past the highest defined sample of the charts packed
// so far; a chart goes where its dilated lower envelope rests on or above the horizon, which keeps every
// pair of charts at Chebyshev distance > g, so with g >= 1 no 2×2 quad holds samples of two charts.
//
// Search: every scale of the 1% walk is rasterized (all charts × orientations, in parallel) and tested in
// turn; a scale is rejected without packing when an area bound proves no rectangle can hold it (each chart
// dilated by [0,g]² is disjoint from the others and lies in (W+g)×(H+g)). Otherwise every width is packed
// at its tallest allowed height and the rectangle cropped to the charts; a Tetris run stops as soon as the
// charts left exceed the free space above its horizon. Only at the scale that fits are lower heights tried
// as well (refine_heights), to find a smaller rectangle: a lower height can change the greedy choices, and
// one that fits where the tallest does not is not searched for at the scales that fail. That refined sweep
// also lets a small chart with no place on the horizon or in a gap go anywhere clear (placeAnywhere): too
// slow for every scale of the walk, it shrinks the rectangle at the one that fits (horse, 64K: 495×132 →
// 318×204, packing 73.9% → 74.4%, pack 2.42 → 2.46 s).
#include "pack.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <numeric>
#include <thread>

#include "raster.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wshadow=local"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#endif
#define STB_IMAGE_WRITE_STATIC  // file-local symbols: other stages may embed their own copy
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace mcgim {
namespace {

// Lower envelope of a dilated column with no sample: never the column that lifts a chart.
constexpr int kEmptyColumn = 1 << 29;
// Heights below this run the placement search in 16-bit lanes.
constexpr int kShortLimit = 16000;
// Probe columns per chart (placeChart): the lowest column of each of this many equal slices.
constexpr int kProbes = 8;
// Consecutive failed heights after which the height refinement of one width stops.
constexpr int kRefineFailures = 2;
// The walk gives up when the footprints' area bound has not decreased for this many scales (the charts
// have reached the smallest discrete shapes rasterization makes), or below this fraction of the start scale.
constexpr int kStagnantScales = 25;
constexpr double kMinScaleFraction = 1e-3;
// Budget retries (×1.25 each) when re-checking the budget reported by a failed walk.
constexpr int kBudgetChecks = 4;

template <class F>
void parallelFor(size_t n, int threads, F&& f) {
  int workers = std::max(1, std::min<int>(threads, int(n)));
  if (workers <= 1) {
    for (size_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next.fetch_add(1); i < n; i = next.fetch_add(1)) f(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

// A footprint prepared for the packer: dilated by the gutter and profiled per dilated column.
struct Shape {
  int w = 0, h = 0;            // raw box
  int dw = 0, dh = 0;          // dilated box: raw box + 2g per axis; raw (0,0) sits at dilated (g,g)
  std::vector<int> bottom;     // per dilated column: lowest dilated row, kEmptyColumn when none
  std::vector<int> raw_top;    // per dilated column: 1 + highest raw row (dilated rows), -1 when none
  std::vector<int> raw_low;    // per dilated column: lowest raw row (dilated rows), -1 when none
  std::vector<int> top;        // per dilated column: 1 + highest dilated row, -1 when none
  std::vector<int> empty;      // dilated columns g..g+w−1 (the raw box) without a raw sample
  long long bottom_sum = 0;    // over the raw box's nonempty columns
  int nonempty = 0;
  long long holes = 0;         // in those columns: undefined dilated samples between the lower and upper envelopes
  size_t ur_area = 0;          // |raw ⊕ [0,g]²|: disjoint between charts, inside (W+g)×(H+g)
  size_t defined = 0;
  int x0 = 0, y0 = 0;
  std::vector<int16_t> bottom16;  // bottom with kEmptyColumn as kShortLimit, when every row fits 16 bits
  std::vector<int> probes;        // a few columns that bound the lift from below (see placeChart)
  template <class T>
  const T* bottomAs() const {
    if constexpr (sizeof(T) == 2) return bottom16.data();
    else return bottom.data();
  }
};

// Box dilation of a w×h mask by [−a, b] on both axes into a (w+a+b)×(h+a+b) mask.
std::vector<uint8_t> dilate(const std::vector<uint8_t>& mask, int w, int h, int a, int b) {
  const int ow = w + a + b, oh = h + a + b;
  std::vector<uint8_t> rows(size_t(ow) * size_t(h), 0), out(size_t(ow) * size_t(oh), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (mask[size_t(y) * w + x])
        for (int i = 0; i <= a + b; ++i) rows[size_t(y) * ow + x + i] = 1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < ow; ++x)
      if (rows[size_t(y) * ow + x])
        for (int j = 0; j <= a + b; ++j) out[size_t(y + j) * ow + x] = 1;
  return out;
}

Shape prepareShape(const Footprint& f, int g) {
  Shape s;
  s.w = f.width;
  s.h = f.height;
  s.dw = f.width + 2 * g;
  s.dh = f.height + 2 * g;
  s.defined = f.defined;
  s.x0 = f.x0;
  s.y0 = f.y0;
  if (f.defined == 0) return s;
  std::vector<uint8_t> d = dilate(f.mask, f.width, f.height, g, g);
  s.bottom.assign(size_t(s.dw), kEmptyColumn);
  s.raw_top.assign(size_t(s.dw), -1);
  s.raw_low.assign(size_t(s.dw), -1);
  s.top.assign(size_t(s.dw), -1);
  for (int c = 0; c < s.dw; ++c) {
    int lo = -1, hi = -1, count = 0;
    for (int y = 0; y < s.dh; ++y)
      if (d[size_t(y) * s.dw + c]) {
        if (lo < 0) lo = y;
        hi = y;
        ++count;
      }
    if (lo >= 0) s.bottom[size_t(c)] = lo, s.top[size_t(c)] = hi + 1;
    const int r = c - g;
    if (r < 0 || r >= f.width) continue;
    for (int y = 0; y < f.height; ++y)
      if (f.mask[size_t(y) * f.width + r]) {
        s.raw_low[size_t(c)] = y + g;
        break;
      }
    for (int y = f.height - 1; y >= 0; --y)
      if (f.mask[size_t(y) * f.width + r]) {
        s.raw_top[size_t(c)] = y + g + 1;
        break;
      }
    // Waste is counted under the chart's own columns: gutter columns may hang over the image border.
    if (s.raw_top[size_t(c)] < 0) {
      s.empty.push_back(c);
      continue;
    }
    s.bottom_sum += lo;
    ++s.nonempty;
    s.holes += (hi - lo + 1) - count;
  }
  s.bottom16.resize(s.bottom.size());
  for (size_t c = 0; c < s.bottom.size(); ++c) s.bottom16[c] = int16_t(std::min(s.bottom[c], kShortLimit));
  for (int p = 0; p < kProbes; ++p) {
    const int c0 = p * s.dw / kProbes, c1 = (p + 1) * s.dw / kProbes;
    int arg = -1;
    for (int c = c0; c < c1; ++c)
      if (s.bottom[size_t(c)] != kEmptyColumn && (arg < 0 || s.bottom[size_t(c)] < s.bottom[size_t(arg)])) arg = c;
    if (arg >= 0) s.probes.push_back(arg);
  }
  std::vector<uint8_t> ur = dilate(f.mask, f.width, f.height, 0, g);
  s.ur_area = size_t(std::count(ur.begin(), ur.end(), uint8_t(1)));
  return s;
}

// All charts' shapes at one scale, shapes[chart * orientations + k], with the insertion order.
struct ShapeSet {
  std::vector<Shape> shapes;
  int orientations = 1;
  int gutter = 1;
  size_t charts = 0;
  std::vector<uint32_t> order;       // largest first
  std::vector<size_t> min_ur;        // per chart: min over orientations of ur_area
  std::vector<size_t> remaining_ur;  // per insertion step i: sum of min_ur over order[i..]
  int min_width = 0, min_height = 0; // no rectangle narrower/lower holds every chart in some orientation
  int max_dh = 0;
  std::vector<uint8_t> empty_chart;  // no defined sample in any orientation: placed at (0,0), unpacked
  // At most half the mean chart size (orientation 0): such a chart, with no place on the horizon or in a region,
  // may still go anywhere (placeAnywhere). Larger ones end the run: they rarely find a place that way, and
  // searching for it costs more than the rest of the run.
  std::vector<uint8_t> small_chart;
};

ShapeSet prepareShapes(const std::vector<Footprint>& footprints, int orientations, int gutter, int threads) {
  ShapeSet set;
  set.orientations = orientations;
  set.gutter = gutter;
  set.charts = footprints.size() / size_t(orientations);
  set.shapes.resize(footprints.size());
  parallelFor(footprints.size(), threads, [&](size_t i) { set.shapes[i] = prepareShape(footprints[i], gutter); });
  set.order.resize(set.charts);
  std::iota(set.order.begin(), set.order.end(), 0u);
  auto key = [&](uint32_t a) { return set.shapes[size_t(a) * orientations].defined; };
  std::stable_sort(set.order.begin(), set.order.end(), [&](uint32_t a, uint32_t b) { return key(a) > key(b); });
  size_t total = 0;
  for (size_t c = 0; c < set.charts; ++c) total += set.shapes[c * orientations].defined;
  set.small_chart.assign(set.charts, 0);
  for (size_t c = 0; c < set.charts; ++c) set.small_chart[c] = 2 * set.charts * key(uint32_t(c)) <= total;
  set.min_ur.assign(set.charts, 0);
  set.empty_chart.assign(set.charts, 1);
  for (size_t c = 0; c < set.charts; ++c) {
    size_t m = SIZE_MAX;
    int mw = INT32_MAX, mh = INT32_MAX;
    for (int k = 0; k < orientations; ++k) {
      const Shape& s = set.shapes[c * orientations + size_t(k)];
      set.max_dh = std::max(set.max_dh, s.dh);
      if (s.defined > 0) {
        m = std::min(m, s.ur_area);
        set.empty_chart[c] = 0;
        mw = std::min(mw, s.w);
        mh = std::min(mh, s.h);
      }
    }
    set.min_ur[c] = m == SIZE_MAX ? 0 : m;
    if (mw != INT32_MAX) {
      set.min_width = std::max(set.min_width, mw);
      set.min_height = std::max(set.min_height, mh);
    }
  }
  set.remaining_ur.assign(set.charts + 1, 0);
  for (size_t i = set.charts; i-- > 0;) set.remaining_ur[i] = set.remaining_ur[i + 1] + set.min_ur[set.order[i]];
  return set;
}

struct RunResult {
  bool fits = false;
  int used_w = 0, used_h = 0;  // extent of the defined samples in the image
  std::vector<ChartPlacement> placements;
  size_t defined = 0;
};

// Occupancy below the horizon for the hole placements: per padded column, the raw spans [low, top) of the
// charts packed so far (dilated rows; a chart's column counts as solid between its lowest and highest raw
// sample, as the horizon does). The spans of a column are disjoint (a chart goes where its dilated envelope
// meets none), kept in increasing order, so their ends increase too.
using Span = std::pair<int, int>;
using Spans = std::vector<std::vector<Span>>;

// The first span of `col` that ends above `row` (col.end() when none): the span under `row` is the one before.
std::vector<Span>::const_iterator firstEndingAbove(const std::vector<Span>& col, int row) {
  return std::partition_point(col.begin(), col.end(), [row](const Span& sp) { return sp.second <= row; });
}
void insertSpan(std::vector<Span>& col, Span span) {
  col.insert(std::partition_point(col.begin(), col.end(), [&](const Span& sp) { return sp.first < span.first; }), span);
}

// Upper bound on the ur-dilated area still available (see Shape::ur_area): above the horizon, plus, when
// `spans` is given, every cell of rows [g, horizon) outside the spans (a chart's dilation never meets a span).
size_t freeArea(const std::vector<int>& horizon, int width, int height, int g, const Spans* spans = nullptr) {
  const int wp = width + 2 * g;
  std::vector<int> lo(size_t(wp), INT32_MAX);
  for (int x = g; x < width + g; ++x) {
    int m = 0;
    for (int i = -g; i <= g; ++i) m = std::max(m, horizon[size_t(x + i)]);
    lo[size_t(x)] = g + m;
  }
  size_t total = 0;
  for (int xp = g; xp < wp; ++xp) {
    int m = INT32_MAX;
    for (int x = std::max(g, xp - g); x <= std::min(width + g - 1, xp); ++x) m = std::min(m, lo[size_t(x)]);
    if (m != INT32_MAX && height + 2 * g > m) total += size_t(height + 2 * g - m);
    if (!spans) continue;
    long long below = std::min<long long>(m, height + 2 * g) - g;
    for (const auto& sp : (*spans)[size_t(xp)]) below -= sp.second - sp.first;
    total += size_t(std::max<long long>(below, 0));
  }
  return total;
}

// Weights of the placement cost: waste = gap + holes·holes_weight + top·top_weight (§4.3 is 1, 0).
struct Heuristic {
  int holes_weight = 1;
  int top_weight = 0;
  bool use_holes = false;  // also place charts into the gaps under overhangs (see placeInHoles)
  bool anywhere = false;   // with use_holes: a small chart with no place goes anywhere clear (placeAnywhere)
};

// The best placement of one chart over all its orientations and columns, in horizon element type T
// (int16_t when heights allow: SSE2 has a 16-bit max, so the column loop runs 8 lanes wide).
struct Placement {
  long long waste = std::numeric_limits<long long>::max();
  int top = INT32_MAX, k = -1, x = 0, y = 0;
};

template <class T>
Placement placeChart(const ShapeSet& set, uint32_t chart, const std::vector<T>& horizon,
                     const std::vector<long long>& prefix, int wp, int hp, Heuristic heur, std::vector<T>& lift) {
  const int g = set.gutter, K = set.orientations;
  Placement best;
  for (int k = 0; k < K; ++k) {
    const Shape& s = set.shapes[size_t(chart) * K + size_t(k)];
    if (s.defined == 0 || s.dw > wp || s.dh > hp) continue;
    const T* bottom = s.bottomAs<T>();
    const int dw = s.dw, n = s.nonempty;
    const long long fixed = s.bottom_sum + (long long)heur.holes_weight * s.holes + (long long)heur.top_weight * s.dh;
    const long long slope = n + heur.top_weight;
    // The probe columns bound the lift py from below for every column at once (8 lanes wide), so of the
    // waste: most columns are rejected without the full scan. Rejection is strict, so ties are resolved
    // exactly as without it.
    const int nx = wp - dw + 1;
    std::fill(lift.begin(), lift.begin() + nx, T(0));
    for (int c : s.probes) {
      const T bc = bottom[c];
      const T* hc = horizon.data() + c;
      T* l = lift.data();
      for (int x = 0; x < nx; ++x) {
        const T d = T(hc[x] - bc);
        l[x] = l[x] > d ? l[x] : d;
      }
    }
    for (int x = 0; x < nx; ++x) {
      const T* h = horizon.data() + x;
      long long base = fixed - (prefix[size_t(x + g + s.w)] - prefix[size_t(x + g)]);
      for (int c : s.empty) base += h[c];
      const int lb = lift[size_t(x)];
      if (lb + s.dh > hp || slope * lb + base > best.waste) continue;
      T py = 0;
      for (int c = 0; c < dw; ++c) {
        const T d = T(h[c] - bottom[c]);
        py = py > d ? py : d;
      }
      if (int(py) + s.dh > hp) continue;
      const long long waste = slope * py + base;
      const int top = int(py) + s.dh;
      if (waste < best.waste || (waste == best.waste && top < best.top)) best = {waste, top, k, x, int(py)};
    }
  }
  return best;
}

// A gap left under (or, for a chart placed in a gap, above) a packed chart: consecutive padded columns
// [x0, x1) whose free rows start at floor[x − x0], none shorter than a dilated 1-sample chart.
struct Region {
  int x0 = 0, x1 = 0, max_gap = 0;
  std::vector<int> floor;
};

// One past the highest span of `col` that ends at or below `row` (0 when none): the floor under `row`.
int supportBelow(const std::vector<Span>& col, int row) {
  const auto it = firstEndingAbove(col, row);
  return it == col.begin() ? 0 : std::prev(it)->second;
}

// Work arrays of placeInHoles, kept across the calls of one Tetris run.
struct HoleScratch {
  std::vector<int> floor, py;
};

// §4.3 wasted space generalized to the gaps below the horizon: a chart resting on a region's floor, clear
// of every span, costs the same terms as on the horizon with each column's gap measured down to the span
// under it. Replaces `best` only when strictly cheaper (then lower top), so horizon placements keep ties.

void placeInHoles(const ShapeSet& set, uint32_t chart, const Spans& spans, const std::vector<Region>& regions, int wp,
                  int hp, Heuristic heur, Placement& best, HoleScratch& scratch) {
  const int g = set.gutter, K = set.orientations;
  constexpr int kNoFloor = -(1 << 30);  // a column outside the region: lifts nothing
  for (int k = 0; k < K; ++k) {
    const Shape& s = set.shapes[size_t(chart) * K + size_t(k)];
    if (s.defined == 0 || s.dw > wp || s.dh > hp) continue;
    // py ≥ 0: the holes and top terms of the lowest position bound every position's waste from below.
    if ((long long)heur.holes_weight * s.holes + (long long)heur.top_weight * s.dh > best.waste) continue;
    for (const Region& rg : regions) {
      if (s.dh > rg.max_gap || s.w > rg.x1 - rg.x0) continue;
      const int xa = std::max(0, rg.x0 - g), xb = std::min(wp - s.dw, rg.x1 + g - s.dw);
      if (xb < xa) continue;
      // The rest height of every position at once, py[i] = max over the chart's columns c of the region's
      // floor under column xa + i + c minus the chart's lower envelope there (0 at least): column-major, so
      // the inner loop runs over contiguous positions.
      const int n = xb - xa + 1, base = xa - rg.x0, rw = rg.x1 - rg.x0;
      std::vector<int>& fl = scratch.floor;
      std::vector<int>& pys = scratch.py;
      fl.resize(size_t(n + s.dw - 1));
      for (int j = 0; j < n + s.dw - 1; ++j) {
        const int r = base + j;
        fl[size_t(j)] = r >= 0 && r < rw ? rg.floor[size_t(r)] : kNoFloor;
      }
      pys.assign(size_t(n), 0);
      for (int c = 0; c < s.dw; ++c) {
        const int b = s.bottom[size_t(c)];
        if (b == kEmptyColumn) continue;
        const int* f = fl.data() + c;
        int* py = pys.data();
        for (int i = 0; i < n; ++i) py[i] = std::max(py[i], f[i] - b);
      }
      for (int x = xa; x <= xb; ++x) {
        const int py = pys[size_t(x - xa)];
        const int top = py + s.dh;
        if (top > hp) continue;
        // The waste, slope·py + fixed − Σ support, is the holes and top terms plus one gap per raw column
        // (its lower envelope's row minus the span end under it), each non-negative: summed column by column
        // it only grows, so a position stops as soon as it costs more than the best.
        long long waste = (long long)heur.holes_weight * s.holes + (long long)heur.top_weight * top;
        if (waste > best.waste) continue;
        bool fits = true;
        for (int c = 0; c < s.dw && fits; ++c) {
          if (s.bottom[size_t(c)] == kEmptyColumn) continue;
          const auto& col = spans[size_t(x + c)];
          const int lo = py + s.bottom[size_t(c)];
          const auto above = firstEndingAbove(col, lo);  // the only span [lo, top) can meet first
          fits = above == col.end() || above->first >= py + s.top[size_t(c)];
          if (s.raw_top[size_t(c)] >= 0) {
            waste += lo - (above == col.begin() ? 0 : std::prev(above)->second);
            fits = fits && waste <= best.waste;
          }
        }
        if (fits && (waste < best.waste || (waste == best.waste && top < best.top))) best = {waste, top, k, x, py};
      }
    }
  }
}

// The last resort of a chart with no place on the horizon or in a region: the lowest position anywhere in the
// rectangle clear of every span (columns solid, as for the horizon), lowest top first, then the first
// orientation and column. Per orientation and column the position rises from row 0 past each span it meets,
// so it finds the lowest clear one. Only small charts that would end the run come here (ShapeSet::small_chart):
// a run that fits without it packs exactly as before, so no scale or rectangle that fitted is lost.
Placement placeAnywhere(const ShapeSet& set, uint32_t chart, const Spans& spans, int wp, int hp) {
  const int K = set.orientations;
  Placement best;
  for (int k = 0; k < K; ++k) {
    const Shape& s = set.shapes[size_t(chart) * K + size_t(k)];
    if (s.defined == 0 || s.dw > wp || s.dh > hp) continue;
    for (int x = 0; x + s.dw <= wp; ++x) {
      int y = 0;
      for (int c = 0; c < s.dw && y + s.dh < best.top && y + s.dh <= hp;) {
        if (s.bottom[size_t(c)] == kEmptyColumn) {
          ++c;
          continue;
        }
        const int lo = y + s.bottom[size_t(c)], hi = y + s.top[size_t(c)];
        int lift = -1;  // past the highest span [lo, hi) meets
        const auto& col = spans[size_t(x + c)];
        for (auto it = firstEndingAbove(col, lo); it != col.end() && it->first < hi; ++it)
          lift = it->second - s.bottom[size_t(c)];
        if (lift < 0) {
          ++c;
        } else {
          y = lift;
          c = 0;
        }
      }
      const int top = y + s.dh;
      if (top > hp || top >= best.top) continue;
      best = {0, top, k, x, y};
    }
  }
  return best;
}

// The regions a placed chart leaves: under its raw columns down to the span below, and (when it was placed
// in a gap) above them up to the span above. Call before the chart's spans are added.
void addRegions(const Shape& s, int x, int y, int g, const Spans& spans, std::vector<Region>& regions) {
  for (int side = 0; side < 2; ++side) {
    Region rg;
    auto close = [&] {
      if (rg.x1 > rg.x0) regions.push_back(rg);
      rg = Region{};
    };
    for (int c = 0; c < s.dw; ++c) {
      int floor = 0, gap = 0;
      if (s.raw_top[size_t(c)] >= 0) {
        const auto& col = spans[size_t(x + c)];
        if (side == 0) {
          floor = supportBelow(col, y + s.raw_low[size_t(c)]);
          gap = y + s.raw_low[size_t(c)] - floor;
        } else {
          floor = y + s.raw_top[size_t(c)];
          const auto ceil = std::partition_point(col.begin(), col.end(), [&](const Span& sp) { return sp.first < floor; });
          gap = ceil == col.end() ? 0 : ceil->first - floor;
        }
      }
      if (gap < 1 + 2 * g) {
        close();
        continue;
      }
      if (rg.x1 == rg.x0) rg.x0 = rg.x1 = x + c;
      rg.floor.push_back(floor);
      rg.max_gap = std::max(rg.max_gap, gap);
      ++rg.x1;
    }
    close();
  }
}

// One Tetris run into width×height. Gives up (fits = false) when a chart has no place, when the charts
// left cannot fit in the space above the horizon, or when the used extent's area exceeds area_cap.
template <class T>
RunResult runTetrisAs(const ShapeSet& set, int width, int height, size_t area_cap, Heuristic heur) {
  RunResult r;
  const int g = set.gutter, K = set.orientations;
  const int wp = width + 2 * g, hp = height + 2 * g;
  std::vector<T> horizon(size_t(wp), 0), lift(size_t(wp) + 1, 0);
  std::vector<int> horizon_int(size_t(wp), 0);
  std::vector<long long> prefix(size_t(wp) + 1, 0);
  Spans spans(heur.use_holes ? size_t(wp) : 0);
  std::vector<Region> regions;
  HoleScratch holes;
  r.placements.assign(set.charts, ChartPlacement{});
  for (size_t step = 0; step < set.charts; ++step) {
    if (set.remaining_ur[step] > freeArea(horizon_int, width, height, g, heur.use_holes ? &spans : nullptr)) return r;
    const uint32_t chart = set.order[step];
    if (set.empty_chart[chart]) continue;
    Placement best = placeChart(set, chart, horizon, prefix, wp, hp, heur, lift);
    if (heur.use_holes && !regions.empty()) placeInHoles(set, chart, spans, regions, wp, hp, heur, best, holes);
    if (best.k < 0 && heur.anywhere && heur.use_holes && set.small_chart[chart])
      best = placeAnywhere(set, chart, spans, wp, hp);
    if (best.k < 0) return r;
    const Shape& s = set.shapes[size_t(chart) * K + size_t(best.k)];
    if (heur.use_holes) {
      addRegions(s, best.x, best.y, g, spans, regions);
      for (int c = 0; c < s.dw; ++c)
        if (s.raw_top[size_t(c)] >= 0)
          insertSpan(spans[size_t(best.x + c)], {best.y + s.raw_low[size_t(c)], best.y + s.raw_top[size_t(c)]});
    }
    for (int c = 0; c < s.dw; ++c)
      if (s.raw_top[size_t(c)] >= 0) {
        int& hz = horizon_int[size_t(best.x + c)];
        hz = std::max(hz, best.y + s.raw_top[size_t(c)]);
        horizon[size_t(best.x + c)] = T(hz);
      }
    for (int x = 0; x < wp; ++x) prefix[size_t(x) + 1] = prefix[size_t(x)] + horizon_int[size_t(x)];
    // Raw (0,0) sits at padded (best.x + g, best.y + g), i.e. image (best.x, best.y).
    r.placements[chart] = ChartPlacement{best.k, best.x - s.x0, best.y - s.y0, 0};
    r.used_w = std::max(r.used_w, best.x + s.w);
    r.used_h = std::max(r.used_h, best.y + s.h);
    r.defined += s.defined;
    if (size_t(r.used_w) * size_t(r.used_h) > area_cap) return r;
  }
  r.fits = true;
  return r;
}

// Placement costs tried for every rectangle, keeping the best packing. {2, 0} weighs the holes inside a
// chart's envelopes double (a rotation that avoids them is preferred more strongly than in §4.3), {1, 4}
// adds the chart's top, so low placements win among equally wasteful ones. Chosen on the horse at 16K, 64K
// and 256K and on spot and fandisk at 64K: each alone misses the other's best scale on some of them.
constexpr Heuristic kPortfolio[] = {{2, 0, true}, {1, 4, true}};

RunResult runTetris(const ShapeSet& set, int width, int height, size_t area_cap, Heuristic heur) {
  if (height + 2 * set.gutter < kShortLimit && set.max_dh < kShortLimit)
    return runTetrisAs<int16_t>(set, width, height, area_cap, heur);
  return runTetrisAs<int>(set, width, height, area_cap, heur);
}

int heightHi(int width, size_t budget, double aspect) {
  const double by_aspect = std::ceil(aspect * width) - 1;
  const size_t by_budget = budget / size_t(width);
  return int(std::min<double>(by_aspect, double(std::min<size_t>(by_budget, size_t(INT32_MAX)))));
}
int heightLo(int width, double aspect) { return int(std::floor(width / aspect)) + 1; }

// The run's charts in the smallest rectangle inside width×height that keeps the aspect limit.
Packing cropPacking(RunResult&& r, double aspect) {
  Packing p;
  p.width = std::max(1, r.used_w);
  p.height = std::max(1, r.used_h);
  if (p.width >= aspect * p.height) p.height = heightLo(p.width, aspect);
  if (p.height >= aspect * p.width) p.width = heightLo(p.height, aspect);
  p.placements = std::move(r.placements);
  p.defined = r.defined;
  return p;
}

size_t area(const Packing& p) { return size_t(p.width) * size_t(p.height); }
// Smaller area, then squarer, then narrower.
bool better(const Packing& a, const Packing& b) {
  if (area(a) != area(b)) return area(a) < area(b);
  const int da = std::abs(a.width - a.height), db = std::abs(b.width - b.height);
  if (da != db) return da < db;
  return a.width < b.width;
}

// §4.3 domain dimensions over prepared shapes. Widths are tried at their tallest allowed height; a width
// whose smallest possible rectangle is larger than the best found so far cannot win and is skipped (a
// strict test, so the result does not depend on the order the threads finish in).
std::optional<Packing> sweepRectangles(const ShapeSet& set, const PackOptions& o, bool refine) {
  const double a = o.max_aspect;
  const size_t budget = o.budget;
  const bool unbounded = budget == SIZE_MAX;
  const size_t lb = set.remaining_ur.empty() ? 0 : set.remaining_ur[0];
  const int g = o.gutter;
  // A width no chart reaches across needs at least this many columns.
  int w_first = std::max(1, set.min_width);
  std::atomic<size_t> best_area{SIZE_MAX};
  std::optional<Packing> best;
  auto minimalArea = [&](int w) {
    long long hl = std::max<long long>({heightLo(w, a), set.min_height,
                                        (long long)((lb + size_t(w + g) - 1) / size_t(w + g)) - g});
    return size_t(w) * size_t(std::max<long long>(hl, 1));
  };
  auto tryWidth = [&](int w) -> std::optional<Packing> {
    const int hh = heightHi(w, budget, a);
    if (hh < heightLo(w, a) || hh < set.min_height) return std::nullopt;
    if ((size_t(w + g) * size_t(hh + g)) < lb) return std::nullopt;
    if (minimalArea(w) > best_area.load()) return std::nullopt;
    std::optional<Packing> best_w;
    for (Heuristic heur : kPortfolio) {
      heur.use_holes = o.use_holes;
      heur.anywhere = refine;
      // With refinement a width's first run is not capped: its lower heights may still win.
      RunResult r = runTetris(set, w, hh, refine ? SIZE_MAX : best_area.load(), heur);
      if (!r.fits) continue;
      int used_h = r.used_h;
      Packing p = cropPacking(std::move(r), a);
      if (refine) {
        int failures = 0;
        for (int h = used_h - 1; h >= std::max(heightLo(w, a), set.min_height) && failures < kRefineFailures; --h) {
          if (size_t(w + g) * size_t(h + g) < lb) break;
          RunResult q = runTetris(set, w, h, area(p), heur);
          if (!q.fits) {
            ++failures;
            continue;
          }
          failures = 0;
          h = q.used_h;
          Packing c = cropPacking(std::move(q), a);
          if (better(c, p)) p = std::move(c);
        }
      }
      if (!best_w || better(p, *best_w)) best_w = std::move(p);
    }
    if (!best_w) return std::nullopt;
    Packing& p = *best_w;
    size_t cur = best_area.load();
    while (area(p) < cur && !best_area.compare_exchange_weak(cur, area(p))) {
    }
    return p;
  };
  auto consider = [&](std::optional<Packing>& p) {
    if (p && (!best || better(*p, *best))) best = std::move(p);
  };
  if (!unbounded) {
    int w_last = w_first;
    while (size_t(w_last + 1) * size_t(heightLo(w_last + 1, a)) <= budget) ++w_last;
    if (w_last < w_first) return std::nullopt;
    std::vector<std::optional<Packing>> results(size_t(w_last - w_first + 1));
    parallelFor(results.size(), o.threads, [&](size_t i) { results[i] = tryWidth(w_first + int(i)); });
    for (auto& r : results) consider(r);
    return best;
  }
  // Unbounded: batches of widths until no wider rectangle can be smaller than the best.
  const int batch = 32;
  for (int w0 = w_first;; w0 += batch) {
    if (best && minimalArea(w0) > area(*best)) break;
    std::vector<std::optional<Packing>> results(batch);
    parallelFor(results.size(), o.threads, [&](size_t i) { results[i] = tryWidth(w0 + int(i)); });
    for (auto& r : results) consider(r);
    if (w0 > (1 << 24)) break;
  }
  return best;
}

struct WalkResult {
  std::optional<Layout> layout;
  std::vector<Footprint> last_footprints;  // the smallest scale tried, when nothing fit
  double last_scale = 0;
};

// All charts × orientations at one scale; orientation 0 is taken from `first` when given.
std::vector<Footprint> footprintsAt(size_t chart_count, const FootprintFn& fn, double scale, int K, int threads,
                                    std::vector<Footprint>* first = nullptr) {
  std::vector<Footprint> f(chart_count * size_t(K));
  parallelFor(f.size(), threads, [&](size_t i) {
    const size_t c = i / size_t(K);
    const int k = int(i % size_t(K));
    if (k == 0 && first && first->size() == chart_count) f[i] = std::move((*first)[c]);
    else f[i] = fn(c, scale, k);
  });
  return f;
}

size_t definedSum(const std::vector<Footprint>& f) {
  size_t n = 0;
  for (const Footprint& x : f) n += x.defined;
  return n;
}

Result<WalkResult> walkScales(size_t chart_count, double uv_area, const FootprintFn& fn, const PackOptions& o,
                              Progress& progress) {
  WalkResult out;
  const int K = o.orientations;
  const double s0 = std::sqrt(double(o.budget) / uv_area);
  auto scaleAt = [&](int i) { return s0 * std::pow(1.0 - o.scale_step, i); };
  // §4.3 "we initially set this scaling factor assuming 100% packing efficiency": the walk starts at the
  // first scale of the grid s0·(1−step)^i whose rasterized charts (orientation 0) hold at most the budget,
  // found from a prediction by area (samples ∝ scale²) corrected by rasterizing orientation 0 only.
  std::vector<std::vector<Footprint>> first_orientation;
  std::vector<int> first_index;
  auto orientation0 = [&](int i) {
    std::vector<Footprint> f(chart_count);
    parallelFor(chart_count, o.threads, [&](size_t c) { f[c] = fn(c, scaleAt(i), 0); });
    const size_t d = definedSum(f);
    first_orientation.push_back(std::move(f));
    first_index.push_back(i);
    return d;
  };
  const int last_index = int(std::floor(std::log(kMinScaleFraction) / std::log(1.0 - o.scale_step)));
  int start = 0;
  size_t d = orientation0(0);
  if (d > o.budget) {
    start = std::max(1, int(std::ceil(std::log(double(o.budget) / double(d)) / (2 * std::log(1.0 - o.scale_step)))));
    start = std::min(start, last_index);
    size_t lowest = SIZE_MAX;
    // Past the smallest discrete shapes the count stops falling; the walk below then ends on its own tests.
    for (int stagnant = 0; start < last_index && stagnant < kStagnantScales && (d = orientation0(start)) > o.budget;
         ++start)
      stagnant = d < lowest ? (lowest = d, 0) : stagnant + 1;
    while (start > 1 && d <= o.budget && orientation0(start - 1) <= o.budget) --start;
  }
  // One attempt: the charts at scale index `index`, all orientations, swept over the rectangles at their
  // tallest heights (whether the scale fits); `finish` then refines the rectangle of a scale that fits.
  struct Attempt {
    int index = 0;
    std::vector<Footprint> footprints;
    ShapeSet set;
    std::optional<Packing> packing;
  };
  int attempts = 0;
  auto attemptAt = [&](int index) {
    Attempt a;
    ++attempts;
    a.index = index;
    std::vector<Footprint>* cached = nullptr;
    for (size_t j = 0; j < first_index.size(); ++j)
      if (first_index[j] == index) cached = &first_orientation[j];
    a.footprints = footprintsAt(chart_count, fn, scaleAt(index), K, o.threads, cached);
    a.set = prepareShapes(a.footprints, K, o.gutter, o.threads);
    a.packing = sweepRectangles(a.set, o, false);
    return a;
  };
  auto finish = [&](Attempt& a) {
    if (o.refine_heights)
      if (std::optional<Packing> refined = sweepRectangles(a.set, o, true)) a.packing = std::move(refined);
    Packing& p = *a.packing;
    Layout l;
    l.width = p.width;
    l.height = p.height;
    l.orientations = K;
    l.scale = scaleAt(a.index);
    l.placements = std::move(p.placements);
    for (auto& pl : l.placements) pl.scale = l.scale;
    l.defined_samples = p.defined;
    l.packing_efficiency = double(p.defined) / (double(l.width) * double(l.height));
    l.scale_attempts = attempts;
    l.scale_index = a.index;
    l.start_scale = s0;
    l.gutter = o.gutter;
    return l;
  };
  int first = start;
  if (o.start_scale_hint > 0 && std::isfinite(o.start_scale_hint)) {
    const int hinted = int(std::lround(std::log(o.start_scale_hint / s0) / std::log(1.0 - o.scale_step))) - 1;
    first = std::clamp(hinted, start, last_index);
  }
  size_t lowest_lb = SIZE_MAX;
  int stagnant = 0;
  for (int index = first;; ++index) {
    if (progress.cancelled()) return makeError(ErrorCode::Internal, "pack: cancelled");
    Attempt a = attemptAt(index);
    if (a.packing) {
      // A hinted start that fits: the scales above it may fit too.
      for (int up = index - 1; index == first && up >= start && !progress.cancelled(); --up) {
        Attempt above = attemptAt(up);
        if (!above.packing) break;
        a = std::move(above);
      }
      out.layout = finish(a);
      progress.update(1.0);
      return out;
    }
    const size_t lower_bound = a.set.remaining_ur.empty() ? 0 : a.set.remaining_ur[0];
    if (lower_bound < lowest_lb) {
      lowest_lb = lower_bound;
      stagnant = 0;
    } else {
      ++stagnant;
    }
    if (stagnant >= kStagnantScales || scaleAt(index + 1) < s0 * kMinScaleFraction) {
      out.last_footprints = std::move(a.footprints);
      out.last_scale = scaleAt(index);
      return out;
    }
    progress.update(std::min(0.99, 1.0 - (scaleAt(index + 1) / s0) * (scaleAt(index + 1) / s0)));
  }
}

Status checkOptions(const PackOptions& o) {
  if (o.budget < 1) return makeError(ErrorCode::BadUsage, "pack: budget must be at least 1 sample");
  if (!(o.max_aspect > 1)) return makeError(ErrorCode::BadUsage, "pack: max_aspect must exceed 1");
  if (o.orientations < 1) return makeError(ErrorCode::BadUsage, "pack: orientations must be at least 1");
  if (o.gutter < 0) return makeError(ErrorCode::BadUsage, "pack: gutter must be non-negative");
  if (!(o.scale_step > 0 && o.scale_step < 1)) return makeError(ErrorCode::BadUsage, "pack: scale_step must be in (0,1)");
  if (o.grow_charts && !(o.grow_step > 0 && o.grow_step < 1))
    return makeError(ErrorCode::BadUsage, "pack: grow_step must be in (0,1)");
  if (o.grow_window < 0 || !(o.grow_stretch_loss >= 0))
    return makeError(ErrorCode::BadUsage, "pack: grow_window and grow_stretch_loss must be non-negative");
  return okStatus();
}

// A chart's footprint (§4.3: its defined samples, as §4.4 rasterizes them) at a scale and orientation.
Footprint rasterFootprint(const Mesh& mesh, const Chart& chart, const ChartParam& param, const UvEdges& edges,
                          double scale, int k, int K) {
  ChartRaster r = rasterizeChart(mesh, chart, param, scale, k, K, edges);
  std::vector<uint8_t> defined(r.kind.size());
  for (size_t i = 0; i < r.kind.size(); ++i) defined[i] = r.kind[i] != SampleKind::Undefined;
  return makeFootprint(r.width, r.height, defined);
}

// Colour of chart c: hues spaced by the golden angle, so neighbouring ids differ.
std::array<uint8_t, 3> chartColour(uint32_t c) {
  const double hue = std::fmod(double(c) * 0.6180339887498949, 1.0) * 6.0;
  const double sat = 0.55 + 0.35 * double((c / 7) % 2), val = 0.95 - 0.25 * double((c / 3) % 2);
  const int i = int(hue);
  const double f = hue - i, p = val * (1 - sat), q = val * (1 - sat * f), t = val * (1 - sat * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (i % 6) {
    case 0: r = val, g = t, b = p; break;
    case 1: r = q, g = val, b = p; break;
    case 2: r = p, g = val, b = t; break;
    case 3: r = p, g = q, b = val; break;
    case 4: r = t, g = p, b = val; break;
    default: r = val, g = p, b = q; break;
  }
  return {uint8_t(r * 255 + 0.5), uint8_t(g * 255 + 0.5), uint8_t(b * 255 + 0.5)};
}

}  // namespace

Footprint makeFootprint(int width, int height, const std::vector<uint8_t>& defined) {
  Footprint f;
  int x_lo = width, x_hi = -1, y_lo = height, y_hi = -1;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (defined[size_t(y) * width + x]) {
        x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
        y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
      }
  if (x_hi < 0) return f;
  f.x0 = x_lo;
  f.y0 = y_lo;
  f.width = x_hi - x_lo + 1;
  f.height = y_hi - y_lo + 1;
  f.mask.assign(size_t(f.width) * f.height, 0);
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x)
      if (defined[size_t(y + y_lo) * width + x + x_lo]) {
        f.mask[size_t(y) * f.width + x] = 1;
        ++f.defined;
      }
  return f;
}

std::optional<Packing> packTetris(const std::vector<Footprint>& footprints, int orientations, int width, int height,
                                  int gutter) {
  if (orientations < 1 || width < 1 || height < 1 || footprints.size() % size_t(orientations) != 0)
    return std::nullopt;
  ShapeSet set = prepareShapes(footprints, orientations, gutter, 1);
  RunResult r = runTetris(set, width, height, SIZE_MAX, kPortfolio[0]);
  if (!r.fits) return std::nullopt;
  Packing p;
  p.width = width;
  p.height = height;
  p.placements = std::move(r.placements);
  p.defined = r.defined;
  return p;
}

std::optional<Packing> packBestRectangle(const std::vector<Footprint>& footprints, const PackOptions& options) {
  if (!checkOptions(options) || footprints.size() % size_t(options.orientations) != 0) return std::nullopt;
  ShapeSet set = prepareShapes(footprints, options.orientations, options.gutter, options.threads);
  std::optional<Packing> p = sweepRectangles(set, options, false);
  if (p && options.refine_heights) p = sweepRectangles(set, options, true);
  return p;
}

Result<Layout> packFootprints(size_t chart_count, double uv_area, const FootprintFn& footprint,
                              const PackOptions& options, Progress& progress) {
  if (Status st = checkOptions(options); !st) return st.error();
  if (chart_count == 0) return makeError(ErrorCode::BadInput, "pack: the atlas has no charts");
  if (!(uv_area > 0) || !std::isfinite(uv_area))
    return makeError(ErrorCode::BadInput, "pack: the charts' uv area is not positive");
  auto walk = walkScales(chart_count, uv_area, footprint, options, progress);
  if (!walk) return walk.error();
  if (walk->layout) return std::move(*walk->layout);
  // Nothing fits: the smallest rectangle of the smallest scale tried, re-checked through the walk itself.
  PackOptions unbounded = options;
  unbounded.budget = SIZE_MAX;
  unbounded.refine_heights = true;
  std::optional<Packing> p = packBestRectangle(walk->last_footprints, unbounded);
  std::string why = "pack: no chart scale fits a budget of " + std::to_string(options.budget) + " samples";
  if (!p) return makeError(ErrorCode::Budget, why);
  size_t need = area(*p);
  for (int i = 0; i < kBudgetChecks && need > options.budget; ++i) {
    PackOptions retry = options;
    retry.budget = need;
    auto again = walkScales(chart_count, uv_area, footprint, retry, progress);
    if (again && again->layout)
      return makeError(ErrorCode::Budget, why + "; the smallest budget that fits is " + std::to_string(need));
    need = size_t(std::ceil(double(need) * 1.25));
  }
  return makeError(ErrorCode::Budget, why + "; it needs more than " + std::to_string(area(*p)));
}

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
  if (Status st = checkOptions(options); !st) return st.error();
  const double g = options.gutter;
  const double per_chart = (1 + g) * (3 + g);
  const double room = double(options.budget) + 2.5 * g * std::sqrt(double(options.budget)) + g * g;
  if (double(n) * per_chart > room) {
    const size_t need = size_t(std::ceil(double(n) * per_chart));
    return makeError(ErrorCode::Budget,
                     "pack: " + std::to_string(n) + " charts need more than " + std::to_string(need) +
                         " samples (each at least 3 and its gutter), more than the budget of " +
                         std::to_string(options.budget) + " holds; use fewer charts (a mesh has one per connected component at least)",
                     {}, Error::Remedy::Final);
  }
  auto multiplier = [&](size_t c) { return m.empty() ? 1.0 : m[c]; };
  double uv_area = 0;
  for (size_t c = 0; c < n; ++c) {
    const ChartParam& p = atlas.charts[c];
    double a = p.uv_area;
    if (!(a > 0)) {
      a = 0;
      for (const Face& f : p.faces)
        a += 0.5 * std::abs(cross(p.uv[f[1]] - p.uv[f[0]], p.uv[f[2]] - p.uv[f[0]]));
    }
    uv_area += a * multiplier(c) * multiplier(c);
  }
  const int K = options.orientations;
  std::vector<UvEdges> edges(n);
  parallelFor(n, options.threads, [&](size_t c) { edges[c] = chartBoundaryEdges(atlas.charts[c]); });
  FootprintFn at_scale = [&](size_t c, double scale, int k) {
    return rasterFootprint(mesh, charts.charts[c], atlas.charts[c], edges[c], scale, k, K);
  };
  FootprintFn fn = [&](size_t c, double scale, int k) { return at_scale(c, scale * multiplier(c), k); };
  Result<Layout> layout = packFootprints(charts.charts.size(), uv_area, fn, options, progress);
  if (layout) {
    for (size_t c = 0; c < layout->placements.size(); ++c) layout->placements[c].scale = layout->scale * multiplier(c);
    growCharts(*layout, at_scale, chartStretch(atlas), options);
  }
  return layout;
}

std::vector<uint32_t> layoutChartMap(const Layout& layout, const std::vector<Footprint>& placed) {
  std::vector<uint32_t> map(size_t(layout.width) * size_t(layout.height), kNoPackedChart);
  for (size_t c = 0; c < placed.size() && c < layout.placements.size(); ++c) {
    const Footprint& f = placed[c];
    const ChartPlacement& p = layout.placements[c];
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        if (!f.mask[size_t(y) * f.width + x]) continue;
        const int ix = p.x + f.x0 + x, iy = p.y + f.y0 + y;
        if (ix < 0 || iy < 0 || ix >= layout.width || iy >= layout.height) continue;
        map[size_t(iy) * layout.width + ix] = uint32_t(c);
      }
  }
  return map;
}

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
  std::vector<uint32_t> map = layoutChartMap(layout, placed);
  auto centroid = [](const Footprint& f) {
    double x = 0, y = 0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i)
        if (f.mask[size_t(j) * f.width + i]) x += i + f.x0, y += j + f.y0;
    return Vec2{x / double(f.defined), y / double(f.defined)};
  };
  // Whether f with raster sample (0,0) at (px, py) lies inside and `g` samples (Chebyshev) clear of other charts.
  auto clear = [&](const Footprint& f, int px, int py, uint32_t self) {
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
  };
  std::vector<uint8_t> done(n, 0), grew(n, 0);
  for (size_t c = 0; c < n; ++c) done[c] = placed[c].defined == 0;
  for (;;) {
    size_t c = n;
    for (size_t i = 0; i < n; ++i)
      if (!done[i] && (c == n || multiplier[i] < multiplier[c] ||
                       (multiplier[i] == multiplier[c] && placed[i].defined > placed[c].defined)))
        c = i;
    if (c == n) break;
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
    bool found = false;
    int fx = 0, fy = 0;
    for (int r = 0; r <= options.grow_window && !found; ++r)
      for (int dy = -r; dy <= r && !found; ++dy)
        for (int dx = -r; dx <= r && !found; ++dx)
          if (std::max(std::abs(dx), std::abs(dy)) == r && clear(f, bx + dx, by + dy, uint32_t(c))) {
            found = true;
            fx = bx + dx;
            fy = by + dy;
          }
    if (!found) {
      done[c] = 1;
      continue;
    }
    const Footprint& old = placed[c];
    for (int j = 0; j < old.height; ++j)
      for (int i = 0; i < old.width; ++i)
        if (old.mask[size_t(j) * old.width + i]) map[size_t(p.y + old.y0 + j) * w + size_t(p.x + old.x0 + i)] = kNoPackedChart;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i)
        if (f.mask[size_t(j) * f.width + i]) map[size_t(fy + f.y0 + j) * w + size_t(fx + f.x0 + i)] = uint32_t(c);
    layout.defined_samples += f.defined - placed[c].defined;
    placed[c] = std::move(f);
    p.x = fx;
    p.y = fy;
    p.scale = scale;
    multiplier = std::move(trial);
    grew[c] = 1;
    ++layout.grow_steps;
  }
  layout.grown_charts = size_t(std::count(grew.begin(), grew.end(), uint8_t(1)));
  layout.packing_efficiency = double(layout.defined_samples) / (double(w) * double(h));
  layout.stretch_efficiency = stretchEfficiency(stretch, multiplier);
}

std::vector<Footprint> layoutFootprints(const Mesh& mesh, const Charts& charts, const Atlas& atlas,
                                        const Layout& layout, int threads) {
  std::vector<Footprint> f(std::min(layout.placements.size(), charts.charts.size()));
  parallelFor(f.size(), threads, [&](size_t c) {
    const ChartPlacement& p = layout.placements[c];
    f[c] = rasterFootprint(mesh, charts.charts[c], atlas.charts[c], chartBoundaryEdges(atlas.charts[c]),
                           p.scale > 0 ? p.scale : layout.scale, p.orientation, layout.orientations);
  });
  return f;
}

Status writeChartMapPng(int width, int height, const std::vector<uint32_t>& chart_map, const std::string& path) {
  if (width < 1 || height < 1 || chart_map.size() != size_t(width) * size_t(height))
    return makeError(ErrorCode::BadUsage, path + ": chart map does not match " + std::to_string(width) + "x" +
                                              std::to_string(height));
  std::vector<uint8_t> rgb(chart_map.size() * 3, 0);
  for (size_t i = 0; i < chart_map.size(); ++i)
    if (chart_map[i] != kNoPackedChart) {
      auto c = chartColour(chart_map[i]);
      std::memcpy(&rgb[i * 3], c.data(), 3);
    }
  if (!stbi_write_png(path.c_str(), width, height, 3, rgb.data(), width * 3))
    return makeError(ErrorCode::Io, path + ": cannot write");
  return okStatus();
}

Status writeLayoutPng(const Mesh& mesh, const Charts& charts, const Atlas& atlas, const Layout& layout,
                      const std::string& path) {
  return writeChartMapPng(layout.width, layout.height,
                          layoutChartMap(layout, layoutFootprints(mesh, charts, atlas, layout)), path);
}

}  // namespace mcgim
