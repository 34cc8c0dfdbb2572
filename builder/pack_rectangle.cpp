// §4.3 domain dimensions (Sander et al. 2003): the smallest rectangle under the sample budget and the aspect
// limit that a Tetris packing of the charts fits, over every width (and, at the scale that fits, lower heights).
#include <algorithm>
#include <atomic>
#include <cmath>

#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"

namespace mcgim::detail {
namespace {

// Consecutive failed heights after which the height refinement of one width stops.
constexpr int kRefineFailures = 2;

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

}  // namespace

size_t area(const Packing& p) { return size_t(p.width) * size_t(p.height); }

namespace {

// Smaller area, then squarer, then narrower.
bool better(const Packing& a, const Packing& b) {
  if (area(a) != area(b)) return area(a) < area(b);
  const int da = std::abs(a.width - a.height), db = std::abs(b.width - b.height);
  if (da != db) return da < db;
  return a.width < b.width;
}

// Width w's packing p (its run used used_h rows) tried at lower heights with the same heuristic, until
// kRefineFailures heights in a row fail; p becomes the best (`better`) of them.
void refineHeight(const ShapeSet& set, int w, int used_h, size_t lb, double aspect, Heuristic heur, Packing& p) {
  const int g = set.gutter;
  int failures = 0;
  for (int h = used_h - 1; h >= std::max(heightLo(w, aspect), set.min_height) && failures < kRefineFailures; --h) {
    if (size_t(w + g) * size_t(h + g) < lb) break;
    RunResult q = runTetris(set, w, h, area(p), heur);
    if (!q.fits) {
      ++failures;
      continue;
    }
    failures = 0;
    h = q.used_h;
    Packing c = cropPacking(std::move(q), aspect);
    if (better(c, p)) p = std::move(c);
  }
}

}  // namespace

std::optional<Packing> sweepRectangles(const ShapeSet& set, const PackOptions& o, bool refine,
                                       std::vector<uint8_t>* settled) {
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
    long long hl = std::max<long long>(
        {heightLo(w, a), set.min_height, (long long)((lb + size_t(w + g) - 1) / size_t(w + g)) - g});
    return size_t(w) * size_t(std::max<long long>(hl, 1));
  };
  constexpr size_t kHeuristics = std::size(kPortfolio);
  auto tryWidth = [&](int w) -> std::optional<Packing> {
    const int hh = heightHi(w, budget, a);
    if (hh < heightLo(w, a) || hh < set.min_height) return std::nullopt;
    if ((size_t(w + g) * size_t(hh + g)) < lb) return std::nullopt;
    if (minimalArea(w) > best_area.load()) return std::nullopt;
    std::optional<Packing> best_w;
    for (size_t hi = 0; hi < kHeuristics; ++hi) {
      Heuristic heur = kPortfolio[hi];
      heur.use_holes = o.use_holes;
      heur.anywhere = refine;
      uint8_t* known = settled ? settled->data() + size_t(w - w_first) * kHeuristics + hi : nullptr;
      if (refine && known && *known) continue;
      // With refinement a width's first run is not capped: its lower heights may still win.
      RunResult r = runTetris(set, w, hh, refine ? SIZE_MAX : best_area.load(), heur);
      if (!refine && known) *known = !r.fits && !r.capped && !r.small_chart_unplaced;
      if (!r.fits) continue;
      const int used_h = r.used_h;
      Packing p = cropPacking(std::move(r), a);
      if (refine) refineHeight(set, w, used_h, lb, a, heur, p);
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
    if (settled && !refine) settled->assign(results.size() * kHeuristics, 0);
    if (settled && settled->size() != results.size() * kHeuristics) settled = nullptr;
    parallelFor(results.size(), [&](size_t i) { results[i] = tryWidth(w_first + int(i)); });
    for (auto& r : results) consider(r);
    return best;
  }
  // Unbounded: batches of widths until no wider rectangle can be smaller than the best.
  settled = nullptr;
  const int batch = 32;
  for (int w0 = w_first;; w0 += batch) {
    if (best && minimalArea(w0) > area(*best)) break;
    std::vector<std::optional<Packing>> results(batch);
    parallelFor(results.size(), [&](size_t i) { results[i] = tryWidth(w0 + int(i)); });
    for (auto& r : results) consider(r);
    if (w0 > (1 << 24)) break;
  }
  return best;
}

}  // namespace mcgim::detail

namespace mcgim {

std::optional<Packing> packBestRectangle(const std::vector<Footprint>& footprints, const PackOptions& options) {
  if (!detail::checkOptions(options) || footprints.size() % size_t(options.orientations) != 0) return std::nullopt;
  detail::ShapeSet set = detail::prepareShapes(footprints, options.orientations, options.gutter);
  std::vector<uint8_t> settled;
  std::optional<Packing> p = detail::sweepRectangles(set, options, false, &settled);
  if (p && options.refine_heights) p = detail::sweepRectangles(set, options, true, &settled);
  return p;
}

}  // namespace mcgim
