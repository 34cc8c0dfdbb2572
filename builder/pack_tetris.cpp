// §4.3 Tetris packing (Lévy, Petitjean, Ray, Maillot 2002, as extended by Sander et al. 2003): the charts'
// footprints prepared for the packer and one greedy run into a rectangle, on the horizon and (beyond the
// paper) in the gaps under overhanging charts.
//
// Coordinates of the packer: the image is padded by the gutter g on every side (padded = image + g), so a
// chart's footprint dilated by g (box radius g) may hang over the image border but its defined samples
// may not. The horizon holds, per padded column, one past the highest defined sample of the charts packed
// so far; a chart goes where its dilated lower envelope rests on or above the horizon, which keeps every
// pair of charts at Chebyshev distance > g, so with g >= 1 no 2×2 quad holds samples of two charts.
#include <algorithm>
#include <limits>
#include <numeric>

#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"

// The packer's integer loops also compiled for AVX2 and picked at run time: integer arithmetic, so the same
// placements on every CPU. GCC only (clang does not multiversion function templates).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define MCGIM_INTEGER_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MCGIM_INTEGER_CLONES
#endif

namespace mcgim::detail {
namespace {

// Probe columns per chart (placeChart): the lowest column of each of this many equal slices.
constexpr int kProbes = 8;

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
  for (int c = 0; c < s.dw; ++c)
    if (s.bottom[size_t(c)] != kEmptyColumn) s.by_height.push_back(c);
  std::stable_sort(s.by_height.begin(), s.by_height.end(), [&](int a, int b) {
    return s.top[size_t(a)] - s.bottom[size_t(a)] > s.top[size_t(b)] - s.bottom[size_t(b)];
  });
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

}  // namespace

ShapeSet prepareShapes(const std::vector<Footprint>& footprints, int orientations, int gutter) {
  ShapeSet set;
  set.orientations = orientations;
  set.gutter = gutter;
  set.charts = footprints.size() / size_t(orientations);
  set.shapes.resize(footprints.size());
  parallelFor(footprints.size(), [&](size_t i) { set.shapes[i] = prepareShape(footprints[i], gutter); });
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

namespace {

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
MCGIM_INTEGER_CLONES size_t freeArea(const std::vector<int>& horizon, int width, int height, int g,
                                     const Spans* spans = nullptr) {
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

// The best placement of one chart over all its orientations and columns, in horizon element type T
// (int16_t when heights allow: SSE2 has a 16-bit max, so the column loop runs 8 lanes wide).
struct Placement {
  long long waste = std::numeric_limits<long long>::max();
  int top = INT32_MAX, k = -1, x = 0, y = 0;
};

template <class T>
MCGIM_INTEGER_CLONES Placement placeChart(const ShapeSet& set, uint32_t chart, const std::vector<T>& horizon,
                                          const std::vector<long long>& prefix, int wp, int hp, Heuristic heur,
                                          std::vector<T>& lift) {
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
  std::vector<int> floor, py, room;
};

// The most rows of [0, hp) that no span of `col` meets in one run. A chart column taller than that run of the
// column under it cannot be clear there, so neither can the chart: hasRoom is a necessary condition of a
// clear position, checked tallest column first.
int longestFreeRun(const std::vector<Span>& col, int hp) {
  int run = 0, free_from = 0;
  for (const Span& sp : col) {
    run = std::max(run, sp.first - free_from);
    free_from = sp.second;
  }
  return std::max(run, hp - free_from);
}
bool hasRoom(const Shape& s, const std::vector<int>& longest, int x) {
  for (int c : s.by_height)
    if (s.top[size_t(c)] - s.bottom[size_t(c)] > longest[size_t(x + c)]) return false;
  return true;
}

// §4.3 wasted space generalized to the gaps below the horizon: a chart resting on a region's floor, clear
// of every span, costs the same terms as on the horizon with each column's gap measured down to the span
// under it. Replaces `best` only when strictly cheaper (then lower top), so horizon placements keep ties.

MCGIM_INTEGER_CLONES void placeInHoles(const ShapeSet& set, uint32_t chart, const Spans& spans,
                                       const std::vector<Region>& regions, const std::vector<int>& longest, int wp,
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
      std::vector<int>& room = scratch.room;
      room.clear();
      for (int x = xa; x <= xb; ++x)
        if (hasRoom(s, longest, x)) room.push_back(x);
      if (room.empty()) continue;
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
      for (int x : room) {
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
// orientation and column. Per orientation and column the position rises from row 0: the columns are visited
// in turn, each lifting it past the spans it meets (every row skipped meets one, so no clear position is
// passed), until a whole round of columns lifts it no more, which is the lowest clear position. Only small
// charts that would end the run come here (ShapeSet::small_chart): a run that fits without it packs exactly
// as before, so no scale or rectangle that fitted is lost.
Placement placeAnywhere(const ShapeSet& set, uint32_t chart, const Spans& spans, const std::vector<int>& longest,
                        int wp, int hp) {
  const int K = set.orientations;
  Placement best;
  for (int k = 0; k < K; ++k) {
    const Shape& s = set.shapes[size_t(chart) * K + size_t(k)];
    if (s.defined == 0 || s.dw > wp || s.dh > hp) continue;
    for (int x = 0; x + s.dw <= wp; ++x) {
      if (!hasRoom(s, longest, x)) continue;
      int y = 0;
      // Columns since the last lift; all of them are clear at y.
      for (int c = 0, clear = 0; clear < s.dw && y + s.dh < best.top && y + s.dh <= hp; ++clear) {
        const int b = s.bottom[size_t(c)];
        if (b != kEmptyColumn) {
          const int height = s.top[size_t(c)] - b;
          const auto& col = spans[size_t(x + c)];
          int lifted = y;
          // Spans are disjoint and sorted: each one the column meets ends below the next one's start.
          for (auto it = firstEndingAbove(col, y + b); it != col.end() && it->first < lifted + b + height; ++it)
            lifted = it->second - b;
          if (lifted != y) {
            y = lifted;
            clear = 0;
          }
        }
        c = c + 1 == s.dw ? 0 : c + 1;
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
          const auto ceil =
              std::partition_point(col.begin(), col.end(), [&](const Span& sp) { return sp.first < floor; });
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
  std::vector<int> longest(heur.use_holes ? size_t(wp) : 0, hp);  // per padded column: longestFreeRun
  std::vector<Region> regions;
  HoleScratch holes;
  r.placements.assign(set.charts, ChartPlacement{});
  for (size_t step = 0; step < set.charts; ++step) {
    if (set.remaining_ur[step] > freeArea(horizon_int, width, height, g, heur.use_holes ? &spans : nullptr)) return r;
    const uint32_t chart = set.order[step];
    if (set.empty_chart[chart]) continue;
    Placement best = placeChart(set, chart, horizon, prefix, wp, hp, heur, lift);
    if (heur.use_holes && !regions.empty())
      placeInHoles(set, chart, spans, regions, longest, wp, hp, heur, best, holes);
    if (best.k < 0 && heur.anywhere && heur.use_holes && set.small_chart[chart])
      best = placeAnywhere(set, chart, spans, longest, wp, hp);
    if (best.k < 0) {
      r.small_chart_unplaced = heur.use_holes && set.small_chart[chart];
      return r;
    }
    const Shape& s = set.shapes[size_t(chart) * K + size_t(best.k)];
    if (heur.use_holes) {
      addRegions(s, best.x, best.y, g, spans, regions);
      for (int c = 0; c < s.dw; ++c)
        if (s.raw_top[size_t(c)] >= 0) {
          std::vector<Span>& col = spans[size_t(best.x + c)];
          insertSpan(col, {best.y + s.raw_low[size_t(c)], best.y + s.raw_top[size_t(c)]});
          longest[size_t(best.x + c)] = longestFreeRun(col, hp);
        }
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
    if (size_t(r.used_w) * size_t(r.used_h) > area_cap) {
      r.capped = true;
      return r;
    }
  }
  r.fits = true;
  return r;
}

}  // namespace

RunResult runTetris(const ShapeSet& set, int width, int height, size_t area_cap, Heuristic heur) {
  if (height + 2 * set.gutter < kShortLimit && set.max_dh < kShortLimit)
    return runTetrisAs<int16_t>(set, width, height, area_cap, heur);
  return runTetrisAs<int>(set, width, height, area_cap, heur);
}

}  // namespace mcgim::detail

namespace mcgim {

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
  if (orientations < 1 || width < 1 || height < 1 || footprints.size() % size_t(orientations) != 0) return std::nullopt;
  detail::ShapeSet set = detail::prepareShapes(footprints, orientations, gutter);
  detail::RunResult r = detail::runTetris(set, width, height, SIZE_MAX, detail::kPortfolio[0]);
  if (!r.fits) return std::nullopt;
  Packing p;
  p.width = width;
  p.height = height;
  p.placements = std::move(r.placements);
  p.defined = r.defined;
  return p;
}

}  // namespace mcgim
