#include "chart_count.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>

namespace mcgim {

namespace {

double score(const ChartCountTry& t) { return t.built ? t.geometry_psnr : -std::numeric_limits<double>::infinity(); }

}  // namespace

Result<ChartCountChoice> climbChartCount(const ChartCountOptions& options,
                                         const std::function<ChartCountTry(int charts)>& attempt) {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<int>& c = options.candidates;
  if (c.empty()) return makeError(ErrorCode::BadUsage, "chart count search: no candidate counts");
  size_t at = 0;
  for (size_t i = 1; i < c.size(); ++i)
    if (std::abs(c[i] - options.start) < std::abs(c[at] - options.start)) at = i;
  ChartCountChoice choice;
  std::vector<std::optional<ChartCountTry>> tried(c.size());
  auto evaluate = [&](size_t i) -> const ChartCountTry& {
    if (!tried[i]) {
      tried[i] = attempt(c[i]);
      choice.tries.push_back(*tried[i]);
    }
    return *tried[i];
  };
  evaluate(at);
  for (;;) {  // the better neighbour while it gains
    size_t best = at;
    for (size_t n : {at - 1, at + 1})  // at - 1 wraps past 0 to a value outside the candidates
      if (n < c.size() && score(evaluate(n)) > score(evaluate(best))) best = n;
    if (best == at) break;
    at = best;
  }
  choice.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!tried[at]->built) return makeError(ErrorCode::BadInput, choice.tries.front().error);
  choice.charts = c[at];
  return choice;
}

}  // namespace mcgim
