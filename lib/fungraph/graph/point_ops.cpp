#include "fungraph/graph/point_ops.h"

#include <open3d/geometry/PointCloud.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace fungraph::graph {
namespace {

// Cells are offset from the cloud's first point so coordinates ~90 m from the origin stay small.
constexpr int64_t kCellBias = int64_t{1} << 20;

// 21 bits per axis around the bias.
uint64_t CellKey(int64_t x, int64_t y, int64_t z) {
  auto part = [](int64_t v) {
    return static_cast<uint64_t>(std::clamp<int64_t>(v + kCellBias, 0, (int64_t{1} << 21) - 1));
  };
  return (part(x) << 42) | (part(y) << 21) | part(z);
}

}  // namespace

PointGrid::PointGrid(const Points& points, double cell_m) : points_(&points), cell_m_(cell_m) {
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

uint64_t PointGrid::Key(int64_t x, int64_t y, int64_t z) const { return CellKey(x, y, z); }

Eigen::Array3i PointGrid::CellOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (p - origin_m_) / cell_m_;
  return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
          static_cast<int>(std::floor(q.z()))};
}

template <class Fn>
void PointGrid::ForEachNear(const Eigen::Vector3d& p, Fn&& fn) const {
  if (empty() || !p.allFinite()) return;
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

bool PointGrid::HasNeighbor(const Eigen::Vector3d& p, double radius_m) const {
  const double r2 = radius_m * radius_m;
  bool found = false;
  ForEachNear(p, [&](uint32_t i) {
    if (((*points_)[i] - p).squaredNorm() <= r2) found = true;
    return !found;
  });
  return found;
}

void PointGrid::NeighborsUnordered(const Eigen::Vector3d& p, double radius_m,
                                   std::vector<uint32_t>& out) const {
  out.clear();
  const double r2 = radius_m * radius_m;
  ForEachNear(p, [&](uint32_t i) {
    if (((*points_)[i] - p).squaredNorm() <= r2) out.push_back(i);
    return true;
  });
}

void PointGrid::Neighbors(const Eigen::Vector3d& p, double radius_m,
                          std::vector<uint32_t>& out) const {
  NeighborsUnordered(p, radius_m, out);
  std::sort(out.begin(), out.end());
}

size_t PointGrid::CountNeighbors(const Eigen::Vector3d& p, double radius_m, size_t stop_at) const {
  const double r2 = radius_m * radius_m;
  size_t n = 0;
  ForEachNear(p, [&](uint32_t i) {
    if (((*points_)[i] - p).squaredNorm() <= r2) ++n;
    return n < stop_at;
  });
  return n;
}

double Overlap(const Points& u, const PointGrid& v_grid, double radius_m) {
  if (u.empty() || v_grid.empty()) return 0.0;
  size_t hits = 0;
  for (const auto& p : u) hits += v_grid.HasNeighbor(p, radius_m);
  return static_cast<double>(hits) / static_cast<double>(u.size());
}

double Overlap(const Points& u, const Points& v, double radius_m) {
  const PointGrid grid(v, radius_m);
  return Overlap(u, grid, radius_m);
}

double GeometricSimilarity(const Points& u, const PointGrid& u_grid, const Points& v,
                           const PointGrid& v_grid, double radius_m) {
  return std::max(Overlap(u, v_grid, radius_m), Overlap(v, u_grid, radius_m));
}

// Exact DBSCAN by cells (Gunawan's grid algorithm): in cells of side eps / sqrt(3) any two points
// are within eps, so the core points of one cell belong to one cluster, and clusters are the
// connected components of cells holding core points, two cells joined when some pair of their core
// points is within eps (cells up to 2 apart per axis). Each point's core test stops at min_points
// neighbours, so dense element segments (a close-up handle: tens of thousands of points, thousands
// within eps of each) cost about N * min_points instead of N * neighbours. Labels are those of the
// textbook algorithm run in index order: clusters numbered by their lowest core point, a border
// point in the lowest-numbered cluster with a core point within eps.
std::vector<int> DbscanLabels(const Points& points, double eps_m, size_t min_points) {
  constexpr int kNoise = -1;
  const size_t n = points.size();
  std::vector<int> labels(n, kNoise);
  if (n == 0) return labels;
  const PointGrid grid(points, eps_m);
  std::vector<uint8_t> core(n, 0);
  for (size_t i = 0; i < n; ++i)
    core[i] = grid.CountNeighbors(points[i], eps_m, min_points) >= min_points;

  // Cells of the core points, keyed like PointGrid's (relative to the first point).
  const double side = eps_m / std::sqrt(3.0) * (1 - 1e-9);  // cell diagonal strictly < eps
  const Eigen::Vector3d origin = points.front();
  const auto cell_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - origin) / side;
    return Eigen::Array3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                          static_cast<int>(std::floor(q.z())));
  };
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  for (size_t i = 0; i < n; ++i)
    if (core[i]) {
      const Eigen::Array3i c = cell_of(points[i]);
      keyed.emplace_back(CellKey(c.x(), c.y(), c.z()), static_cast<uint32_t>(i));
    }
  std::sort(keyed.begin(), keyed.end());
  struct Cell {
    uint32_t begin, end;  // into keyed
    Eigen::Array3i ijk;
  };
  std::vector<Cell> cells;
  std::unordered_map<uint64_t, uint32_t> cell_index;
  for (size_t i = 0; i < keyed.size();) {
    size_t j = i;
    while (j < keyed.size() && keyed[j].first == keyed[i].first) ++j;
    cell_index[keyed[i].first] = static_cast<uint32_t>(cells.size());
    cells.push_back(
        {static_cast<uint32_t>(i), static_cast<uint32_t>(j), cell_of(points[keyed[i].second])});
    i = j;
  }
  std::vector<uint32_t> parent(cells.size());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](uint32_t c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  const double eps2 = eps_m * eps_m;
  for (uint32_t a = 0; a < cells.size(); ++a) {
    for (int dx = -2; dx <= 2; ++dx)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dz = -2; dz <= 2; ++dz) {
          const Eigen::Array3i o = cells[a].ijk + Eigen::Array3i(dx, dy, dz);
          const auto it = cell_index.find(CellKey(o.x(), o.y(), o.z()));
          if (it == cell_index.end() || it->second <= a) continue;  // each pair once
          const uint32_t b = it->second;
          if (find(a) == find(b)) continue;
          const Eigen::Array3d gap =
              (Eigen::Array3d(std::abs(dx), std::abs(dy), std::abs(dz)) - 1).max(0.0) * side;
          if ((gap * gap).sum() > eps2) continue;
          bool joined = false;
          for (uint32_t i = cells[a].begin; i < cells[a].end && !joined; ++i)
            for (uint32_t j = cells[b].begin; j < cells[b].end && !joined; ++j)
              joined = (points[keyed[i].second] - points[keyed[j].second]).squaredNorm() <= eps2;
          if (joined) parent[find(a)] = find(b);
        }
  }
  // Number the components by their lowest core point.
  std::vector<uint32_t> lowest(cells.size(), UINT32_MAX);
  for (const auto& [k, i] : keyed) {
    const uint32_t r = find(cell_index[k]);
    lowest[r] = std::min(lowest[r], i);
  }
  std::vector<std::pair<uint32_t, uint32_t>> roots;  // (lowest core point, root)
  for (uint32_t c = 0; c < cells.size(); ++c)
    if (find(c) == c) roots.emplace_back(lowest[c], c);
  std::sort(roots.begin(), roots.end());
  std::vector<int> cluster_of_root(cells.size(), kNoise);
  for (size_t k = 0; k < roots.size(); ++k) cluster_of_root[roots[k].second] = static_cast<int>(k);
  for (const auto& [k, i] : keyed) labels[i] = cluster_of_root[find(cell_index[k])];
  // Border points: the lowest cluster among their core neighbours.
  std::vector<uint32_t> neighbors;
  for (size_t i = 0; i < n; ++i) {
    if (core[i]) continue;
    grid.NeighborsUnordered(points[i], eps_m, neighbors);
    int best = kNoise;
    for (uint32_t k : neighbors)
      if (core[k] && (best == kNoise || labels[k] < best)) best = labels[k];
    labels[i] = best;
  }
  return labels;
}

Points LargestCluster(const Points& points, double eps_m, size_t min_points) {
  const std::vector<int> labels = DbscanLabels(points, eps_m, min_points);
  const int num_clusters = labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  if (num_clusters <= 0) return {};
  std::vector<size_t> sizes(static_cast<size_t>(num_clusters), 0);
  for (int l : labels)
    if (l >= 0) ++sizes[static_cast<size_t>(l)];
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  Points out;
  out.reserve(sizes[static_cast<size_t>(best)]);
  for (size_t i = 0; i < points.size(); ++i)
    if (labels[i] == best) out.push_back(points[i]);
  return out;
}

Points VoxelDownsample(const Points& points, double voxel_m) {
  if (points.empty() || voxel_m <= 0) return points;
  const Eigen::Vector3d origin = points.front();
  std::unordered_map<uint64_t, uint32_t> slot;
  slot.reserve(points.size() / 2 + 1);
  std::vector<Eigen::Vector3d> sums;
  std::vector<uint32_t> counts;
  for (const auto& p : points) {
    const Eigen::Vector3d q = (p - origin) / voxel_m;
    auto part = [](double v) {
      return static_cast<uint64_t>(std::clamp<int64_t>(
          static_cast<int64_t>(std::floor(v)) + kCellBias, 0, (int64_t{1} << 21) - 1));
    };
    const uint64_t key = (part(q.x()) << 42) | (part(q.y()) << 21) | part(q.z());
    const auto [it, inserted] = slot.try_emplace(key, static_cast<uint32_t>(sums.size()));
    if (inserted) {
      sums.push_back(p);
      counts.push_back(1);
    } else {
      sums[it->second] += p;
      ++counts[it->second];
    }
  }
  Points out(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) out[i] = sums[i] / counts[i];
  return out;
}

void AppendNonRedundant(Points& base, const Points& extra, double radius_m) {
  if (extra.empty()) return;
  if (radius_m <= 0) {
    base.insert(base.end(), extra.begin(), extra.end());
    return;
  }
  const PointGrid base_grid(base, radius_m);
  AppendNonRedundant(base, base_grid, extra, radius_m);
}

void AppendNonRedundant(Points& base, const PointGrid& base_grid, const Points& extra,
                        double radius_m) {
  if (extra.empty()) return;
  if (radius_m <= 0) {
    base.insert(base.end(), extra.begin(), extra.end());
    return;
  }
  const PointGrid extra_grid(extra, radius_m);
  std::vector<uint8_t> accepted(extra.size(), 0);
  std::vector<uint32_t> near;
  for (size_t i = 0; i < extra.size(); ++i) {
    if (base_grid.HasNeighbor(extra[i], radius_m)) continue;
    extra_grid.Neighbors(extra[i], radius_m, near);
    bool redundant = false;
    for (uint32_t j : near) {
      if (j >= i) break;  // ascending: only earlier points can have been accepted
      if (accepted[j]) {
        redundant = true;
        break;
      }
    }
    accepted[i] = !redundant;
  }
  for (size_t i = 0; i < extra.size(); ++i)
    if (accepted[i]) base.push_back(extra[i]);
}

Points RemoveRadiusOutliers(const Points& points, double radius_m, size_t min_neighbors) {
  const PointGrid grid(points, radius_m);
  Points out;
  for (const auto& p : points)
    if (grid.CountNeighbors(p, radius_m, min_neighbors + 1) >= min_neighbors + 1) out.push_back(p);
  return out;
}

Points RemoveStatisticalOutliers(const Points& points, size_t k, double std_ratio) {
  if (points.size() <= k) return points;
  open3d::geometry::PointCloud cloud(points);
  const auto [filtered, kept] = cloud.RemoveStatisticalOutliers(k, std_ratio);
  Points out;
  out.reserve(kept.size());
  std::vector<size_t> order(kept.begin(), kept.end());
  std::sort(order.begin(), order.end());
  for (size_t idx : order) out.push_back(points[idx]);
  return out;
}

Eigen::AlignedBox3d Bounds(const Points& points) {
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  return box;
}

Eigen::Vector3d Mean(const Points& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p;
  return points.empty() ? sum : Eigen::Vector3d(sum / static_cast<double>(points.size()));
}

}  // namespace fungraph::graph
