#pragma once
// The median of a sample (the mean of the two middle values for an even count; 0 when empty).

#include <algorithm>
#include <cstddef>
#include <vector>

namespace terrascope {

inline double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(values.begin(), mid));
}

}  // namespace terrascope
