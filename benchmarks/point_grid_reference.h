#pragma once
// graph::PointGrid as it was before issue 15's lookup work (fungraph 0a397dd): cells in a
// std::unordered_map and 27 lookups per query. Kept only for bench_point_index, as the baseline
// of "grid queries, old vs new" in the same run; not part of the library.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace fungraph::graph::reference {

class PointGrid {
 public:
  PointGrid(const std::vector<Eigen::Vector3d>& points, double cell_m)
      : points_(&points), cell_m_(cell_m) {
    if (points.empty()) return;
    origin_m_ = points.front();
    std::vector<std::pair<uint64_t, uint32_t>> keyed(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Array3i c = CellOf(points[i]);
      keyed[i] = {Key(c.x(), c.y(), c.z()), static_cast<uint32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    order_.resize(keyed.size());
    cells_.reserve(keyed.size() / 4 + 1);
    for (size_t i = 0; i < keyed.size();) {
      size_t j = i;
      while (j < keyed.size() && keyed[j].first == keyed[i].first) {
        order_[j] = keyed[j].second;
        ++j;
      }
      cells_[keyed[i].first] = {static_cast<uint32_t>(i), static_cast<uint32_t>(j - i)};
      i = j;
    }
  }

  bool HasNeighbor(const Eigen::Vector3d& p, double radius_m) const {
    const double r2 = radius_m * radius_m;
    bool found = false;
    ForEachNear(p, [&](uint32_t i) {
      if (((*points_)[i] - p).squaredNorm() <= r2) found = true;
      return !found;
    });
    return found;
  }

  size_t CountNeighbors(const Eigen::Vector3d& p, double radius_m, size_t stop_at) const {
    const double r2 = radius_m * radius_m;
    size_t n = 0;
    ForEachNear(p, [&](uint32_t i) {
      if (((*points_)[i] - p).squaredNorm() <= r2) ++n;
      return n < stop_at;
    });
    return n;
  }

 private:
  struct Range {
    uint32_t begin = 0, count = 0;
  };
  static uint64_t Key(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kCellBias = int64_t{1} << 20;
    auto part = [](int64_t v) {
      return static_cast<uint64_t>(std::clamp<int64_t>(v + kCellBias, 0, (int64_t{1} << 21) - 1));
    };
    return (part(x) << 42) | (part(y) << 21) | part(z);
  }
  Eigen::Array3i CellOf(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = (p - origin_m_) / cell_m_;
    return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
            static_cast<int>(std::floor(q.z()))};
  }
  template <class Fn>
  void ForEachNear(const Eigen::Vector3d& p, Fn&& fn) const {
    if (points_->empty() || !p.allFinite()) return;
    const Eigen::Array3i c = CellOf(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(Key(c.x() + dx, c.y() + dy, c.z() + dz));
          if (it == cells_.end()) continue;
          for (uint32_t k = it->second.begin; k < it->second.begin + it->second.count; ++k)
            if (!fn(order_[k])) return;
        }
  }

  const std::vector<Eigen::Vector3d>* points_;
  double cell_m_;
  Eigen::Vector3d origin_m_ = Eigen::Vector3d::Zero();
  std::vector<uint32_t> order_;
  std::unordered_map<uint64_t, Range> cells_;
};

}  // namespace fungraph::graph::reference
