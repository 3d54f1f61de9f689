#pragma once

#include <cstddef>
#include <vector>

namespace sfvo::eval {

/// Summary of a list of per-pose errors, as evo reports them.
struct ErrorStatistics {
  std::size_t count = 0;  ///< Number of errors summarised; the other fields are 0 when it is 0.
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;  ///< Mean of the two middle values for an even count (numpy's median).
  double std = 0.0;     ///< Population standard deviation (numpy's default, ddof = 0).
  double min = 0.0;
  double max = 0.0;
};

/// Statistics of `errors`; all zero with count 0 for an empty list.
ErrorStatistics compute_statistics(const std::vector<double>& errors);

}  // namespace sfvo::eval
