#pragma once
// Sets of laser-scan vertex indices as sorted unique vectors, shared by the eval scorers.

#include <algorithm>
#include <cstdint>
#include <vector>

namespace fungraph::eval {

inline std::vector<uint32_t> SortedUnique(std::vector<uint32_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// |a ∩ b| of two sorted unique index sets.
inline size_t IntersectionSize(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  size_t n = 0;
  for (size_t i = 0, j = 0; i < a.size() && j < b.size();) {
    if (a[i] < b[j]) {
      ++i;
    } else if (b[j] < a[i]) {
      ++j;
    } else {
      ++n, ++i, ++j;
    }
  }
  return n;
}

}  // namespace fungraph::eval
