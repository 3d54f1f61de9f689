#include "sfvo/eval/statistics.h"

#include <algorithm>
#include <cmath>

namespace sfvo::eval {

ErrorStatistics compute_statistics(const std::vector<double>& errors) {
  ErrorStatistics stats;
  stats.count = errors.size();
  if (errors.empty()) return stats;
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum_squares = 0.0;
  for (double e : errors) {
    sum += e;
    sum_squares += e * e;
  }
  stats.mean = sum / n;
  stats.rmse = std::sqrt(sum_squares / n);
  // Two passes for the variance: sum_squares / n - mean^2 cancels badly when the spread is small.
  double centered = 0.0;
  for (double e : errors) centered += (e - stats.mean) * (e - stats.mean);
  stats.std = std::sqrt(centered / n);
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t mid = sorted.size() / 2;
  stats.median = sorted.size() % 2 == 1 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  stats.min = sorted.front();
  stats.max = sorted.back();
  return stats;
}

}  // namespace sfvo::eval
