// §4.3 scale walk (Sander et al. 2003): the chart scale walked down in 1% steps from 100% packing efficiency
// until a packing of the charts' footprints fits the budget.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "pack.h"
#include "pack_detail.h"
#include "parallel.h"

namespace mcgim::detail {
namespace {

// The walk gives up when the footprints' area bound has not decreased for this many scales (the charts
// have reached the smallest discrete shapes rasterization makes), or below this fraction of the start scale.
constexpr int kStagnantScales = 25;
constexpr double kMinScaleFraction = 1e-3;

struct WalkResult {
  std::optional<Layout> layout;
  std::vector<Footprint> last_footprints;  // the smallest scale tried, when nothing fit
  double last_scale = 0;
};

// All charts × orientations at one scale; orientation 0 is taken from `first` when given.
std::vector<Footprint> footprintsAt(size_t chart_count, const FootprintFn& fn, double scale, int K,
                                    std::vector<Footprint>* first = nullptr) {
  std::vector<Footprint> f(chart_count * size_t(K));
  parallelFor(f.size(), [&](size_t i) {
    const size_t c = i / size_t(K);
    const int k = int(i % size_t(K));
    if (k == 0 && first && first->size() == chart_count)
      f[i] = std::move((*first)[c]);
    else
      f[i] = fn(c, scale, k);
  });
  return f;
}

size_t definedSum(const std::vector<Footprint>& f) {
  size_t n = 0;
  for (const Footprint& x : f) n += x.defined;
  return n;
}

// One attempt of the walk: the charts at scale index `index`, all orientations, and their packing swept over
// the rectangles at their tallest heights (nullopt: the scale does not fit).
struct Attempt {
  int index = 0;
  std::vector<Footprint> footprints;
  ShapeSet set;
  std::optional<Packing> packing;
  std::vector<uint8_t> settled;  // sweepRectangles's runs that stopped for good
};

// The §4.3 walk over the grid s0·(1 − scale_step)^i, s0 = sqrt(budget / uv_area): the orientation-0 footprints
// rasterized while finding its start (reused by the attempt at the same index) and the attempts made.
class ScaleWalk {
 public:
  ScaleWalk(size_t chart_count, double uv_area, const FootprintFn& fn, const PackOptions& o)
      : chart_count_(chart_count),
        fn_(fn),
        o_(o),
        s0_(std::sqrt(double(o.budget) / uv_area)),
        last_index_(int(std::floor(std::log(kMinScaleFraction) / std::log(1.0 - o.scale_step)))) {}

  double s0() const { return s0_; }
  double scaleAt(int i) const { return s0_ * std::pow(1.0 - o_.scale_step, i); }
  int startIndex();
  int firstIndex(int start) const;
  Attempt attemptAt(int index);
  Layout finish(Attempt& a) const;

 private:
  size_t orientation0(int i);

  size_t chart_count_;
  const FootprintFn& fn_;
  const PackOptions& o_;
  double s0_;
  int last_index_;
  std::vector<std::vector<Footprint>> first_orientation_;
  std::vector<int> first_index_;
  int attempts_ = 0;
};

// Rasterizes the charts at scale index i in orientation 0 only, keeps them for attemptAt(i), and returns
// their defined samples.
size_t ScaleWalk::orientation0(int i) {
  std::vector<Footprint> f(chart_count_);
  parallelFor(chart_count_, [&](size_t c) { f[c] = fn_(c, scaleAt(i), 0); });
  const size_t d = definedSum(f);
  first_orientation_.push_back(std::move(f));
  first_index_.push_back(i);
  return d;
}

// §4.3 "we initially set this scaling factor assuming 100% packing efficiency": the walk starts at the
// first scale of the grid s0·(1−step)^i whose rasterized charts (orientation 0) hold at most the budget,
// found from a prediction by area (samples ∝ scale²) corrected by rasterizing orientation 0 only.
int ScaleWalk::startIndex() {
  int start = 0;
  size_t d = orientation0(0);
  if (d > o_.budget) {
    start = std::max(1, int(std::ceil(std::log(double(o_.budget) / double(d)) / (2 * std::log(1.0 - o_.scale_step)))));
    start = std::min(start, last_index_);
    size_t lowest = SIZE_MAX;
    // Past the smallest discrete shapes the count stops falling; the walk below then ends on its own tests.
    for (int stagnant = 0; start < last_index_ && stagnant < kStagnantScales && (d = orientation0(start)) > o_.budget;
         ++start)
      stagnant = d < lowest ? (lowest = d, 0) : stagnant + 1;
    while (start > 1 && d <= o_.budget && orientation0(start - 1) <= o_.budget) --start;
  }
  return start;
}

// The index the walk tries first: `start`, or one step above PackOptions::start_scale_hint (at least `start`).
int ScaleWalk::firstIndex(int start) const {
  int first = start;
  if (o_.start_scale_hint > 0 && std::isfinite(o_.start_scale_hint)) {
    const int hinted = int(std::lround(std::log(o_.start_scale_hint / s0_) / std::log(1.0 - o_.scale_step))) - 1;
    first = std::clamp(hinted, start, last_index_);
  }
  return first;
}

// One attempt: the charts at scale index `index`, all orientations, swept over the rectangles at their
// tallest heights (whether the scale fits); `finish` then refines the rectangle of a scale that fits.
Attempt ScaleWalk::attemptAt(int index) {
  Attempt a;
  ++attempts_;
  a.index = index;
  std::vector<Footprint>* cached = nullptr;
  for (size_t j = 0; j < first_index_.size(); ++j)
    if (first_index_[j] == index) cached = &first_orientation_[j];
  a.footprints = footprintsAt(chart_count_, fn_, scaleAt(index), o_.orientations, cached);
  a.set = prepareShapes(a.footprints, o_.orientations, o_.gutter);
  a.packing = sweepRectangles(a.set, o_, false, &a.settled);
  return a;
}

// The layout of an attempt that fits, its rectangle refined at lower heights (refine_heights).
Layout ScaleWalk::finish(Attempt& a) const {
  if (o_.refine_heights)
    if (std::optional<Packing> refined = sweepRectangles(a.set, o_, true, &a.settled)) a.packing = std::move(refined);
  Packing& p = *a.packing;
  Layout l;
  l.width = p.width;
  l.height = p.height;
  l.orientations = o_.orientations;
  l.scale = scaleAt(a.index);
  l.placements = std::move(p.placements);
  for (auto& pl : l.placements) pl.scale = l.scale;
  l.defined_samples = p.defined;
  l.packing_efficiency = double(p.defined) / (double(l.width) * double(l.height));
  l.scale_attempts = attempts_;
  l.scale_index = a.index;
  l.start_scale = s0_;
  l.gutter = o_.gutter;
  return l;
}

// §4.3's walk from its start down the grid until a scale fits (then, from a hinted start, up while the
// scales above fit too); without a fit, the footprints of the smallest scale tried.
Result<WalkResult> walkScales(size_t chart_count, double uv_area, const FootprintFn& fn, const PackOptions& o,
                              Progress& progress) {
  WalkResult out;
  ScaleWalk walk(chart_count, uv_area, fn, o);
  const int start = walk.startIndex();
  const int first = walk.firstIndex(start);
  const double s0 = walk.s0();
  size_t lowest_lb = SIZE_MAX;
  int stagnant = 0;
  for (int index = first;; ++index) {
    if (progress.cancelled()) return makeError(ErrorCode::Internal, "pack: cancelled");
    Attempt a = walk.attemptAt(index);
    if (a.packing) {
      // A hinted start that fits: the scales above it may fit too.
      for (int up = index - 1; index == first && up >= start && !progress.cancelled(); --up) {
        Attempt above = walk.attemptAt(up);
        if (!above.packing) break;
        a = std::move(above);
      }
      out.layout = walk.finish(a);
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
    if (stagnant >= kStagnantScales || walk.scaleAt(index + 1) < s0 * kMinScaleFraction) {
      out.last_footprints = std::move(a.footprints);
      out.last_scale = walk.scaleAt(index);
      return out;
    }
    progress.update(std::min(0.99, 1.0 - (walk.scaleAt(index + 1) / s0) * (walk.scaleAt(index + 1) / s0)));
  }
}

}  // namespace
}  // namespace mcgim::detail

namespace mcgim {
namespace {

// Budget retries (×1.25 each) when re-checking the budget reported by a failed walk.
constexpr int kBudgetChecks = 4;
// The smallest budget PackOptions::coarse_to_fine walks at.
constexpr size_t kCoarsestBudget = 4096;

// PackOptions::coarse_to_fine: the start_scale_hint for options.budget from the walks at budget/4, budget/16, …
// down to kCoarsestBudget (each hinted by the one below), and the attempts they made; no hint when none applies
// or a coarser walk finds no scale.
std::pair<double, int> coarseHint(size_t chart_count, double uv_area, const FootprintFn& footprint,
                                  const PackOptions& options, Progress& progress) {
  if (!options.coarse_to_fine || options.start_scale_hint > 0) return {0.0, 0};
  std::vector<size_t> budgets;
  for (size_t b = options.budget / 4; b >= kCoarsestBudget; b /= 4) budgets.push_back(b);
  // r(b) = scale² · uv_area / b, the fraction of the budget the walk's scale fills, rises with the budget as
  // the charts' boundary waste falls (∝ 1/sqrt(b): r(4b) − r(b) halves per step), so each walk's hint comes
  // from the last two: r(4b) ≈ r(b) + (r(b) − r(b/4)) / 2; after the first walk, r(4b) ≈ r(b) + (1 − r(b)) / 4.
  // A hint only sets where the walk starts.
  double hint = 0, r_last = 0, r_before = 0;
  int attempts = 0, walks = 0;
  for (size_t i = budgets.size(); i-- > 0;) {
    PackOptions coarse = options;
    coarse.budget = budgets[i];
    coarse.refine_heights = false;  // only the scale is wanted
    coarse.start_scale_hint = hint;
    if (progress.cancelled()) return {0.0, attempts};
    // The progress shown is the walk's at the budget.
    auto walk = detail::walkScales(chart_count, uv_area, footprint, coarse, nullProgress());
    if (!walk || !walk->layout) return {0.0, attempts};
    attempts += walk->layout->scale_attempts;
    r_before = r_last;
    r_last = walk->layout->scale * walk->layout->scale * uv_area / double(budgets[i]);
    const double r_next = ++walks >= 2 ? r_last + std::max(0.0, r_last - r_before) / 2 : r_last + (1 - r_last) / 4;
    const size_t finer = i == 0 ? options.budget : budgets[i - 1];
    hint = std::sqrt(std::min(1.0, r_next) * double(finer) / uv_area);
  }
  return {hint, attempts};
}

}  // namespace

Result<Layout> packFootprints(size_t chart_count, double uv_area, const FootprintFn& footprint,
                              const PackOptions& options, Progress& progress) {
  if (Status st = detail::checkOptions(options); !st) return st.error();
  if (chart_count == 0) return makeError(ErrorCode::BadInput, "pack: the atlas has no charts");
  if (!(uv_area > 0) || !std::isfinite(uv_area))
    return makeError(ErrorCode::BadInput, "pack: the charts' uv area is not positive");
  PackOptions hinted = options;
  const auto [hint, coarse_attempts] = coarseHint(chart_count, uv_area, footprint, options, progress);
  if (hint > 0) hinted.start_scale_hint = hint;
  auto walk = detail::walkScales(chart_count, uv_area, footprint, hinted, progress);
  if (!walk) return walk.error();
  if (walk->layout) {
    walk->layout->coarse_attempts = coarse_attempts;
    return std::move(*walk->layout);
  }
  // Nothing fits: the smallest rectangle of the smallest scale tried, re-checked through the walk itself.
  PackOptions unbounded = options;
  unbounded.budget = SIZE_MAX;
  unbounded.refine_heights = true;
  std::optional<Packing> p = packBestRectangle(walk->last_footprints, unbounded);
  std::string why = "pack: no chart scale fits a budget of " + std::to_string(options.budget) + " samples";
  if (!p) return makeError(ErrorCode::Budget, why);
  size_t need = detail::area(*p);
  for (int i = 0; i < kBudgetChecks && need > options.budget; ++i) {
    PackOptions retry = options;
    retry.budget = need;
    auto again = detail::walkScales(chart_count, uv_area, footprint, retry, progress);
    if (again && again->layout) return makeBudgetError(why, need);
    need = size_t(std::ceil(double(need) * 1.25));
  }
  return makeError(ErrorCode::Budget, why + "; it needs more than " + std::to_string(detail::area(*p)));
}

}  // namespace mcgim
