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

namespace {

// CellKey never sets the top bit, so this key marks a free slot.
constexpr uint64_t kEmptySlot = ~uint64_t{0};

size_t SlotOf(uint64_t key, int shift) {  // Fibonacci hashing
  return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift);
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
  size_t num_cells = 0;
  for (size_t i = 0; i < keyed.size(); ++i)
    num_cells += i == 0 || keyed[i].first != keyed[i - 1].first;
  int bits = 4;
  while ((size_t{1} << bits) < 2 * num_cells) ++bits;
  slot_shift_ = 64 - bits;
  slot_keys_.assign(size_t{1} << bits, kEmptySlot);
  slot_ranges_.assign(size_t{1} << bits, Range{});
  const size_t mask = (size_t{1} << bits) - 1;
  order_.resize(keyed.size());
  for (size_t i = 0; i < keyed.size();) {
    size_t j = i;
    while (j < keyed.size() && keyed[j].first == keyed[i].first) {
      order_[j] = keyed[j].second;
      ++j;
    }
    size_t slot = SlotOf(keyed[i].first, slot_shift_);
    while (slot_keys_[slot] != kEmptySlot) slot = (slot + 1) & mask;
    slot_keys_[slot] = keyed[i].first;
    slot_ranges_[slot] = {static_cast<uint32_t>(i), static_cast<uint32_t>(j - i)};
    i = j;
  }
}

PointGrid::Range PointGrid::Find(uint64_t key) const {
  const size_t mask = slot_keys_.size() - 1;
  for (size_t slot = SlotOf(key, slot_shift_);; slot = (slot + 1) & mask) {
    if (slot_keys_[slot] == key) return slot_ranges_[slot];
    if (slot_keys_[slot] == kEmptySlot) return {};
  }
}

uint64_t PointGrid::Key(int64_t x, int64_t y, int64_t z) const { return CellKey(x, y, z); }

Eigen::Array3i PointGrid::CellOf(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = (p - origin_m_) / cell_m_;
  return {static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
          static_cast<int>(std::floor(q.z()))};
}

template <class Fn>
void PointGrid::Searcher::ForEachNear(const Eigen::Vector3d& p, Fn&& fn) {
  if (grid_.empty() || !p.allFinite()) return;
  const Eigen::Array3i c = grid_.CellOf(p);
  if (!cached_ || (c != cell_).any()) {
    // The query's own cell first: in dense clouds it holds most neighbours, so any-neighbour and
    // count-up-to tests stop sooner (their answers do not depend on the visit order).
    near_[0] = grid_.Find(grid_.Key(c.x(), c.y(), c.z()));
    size_t k = 1;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (dx || dy || dz)
            near_[k++] = grid_.Find(grid_.Key(c.x() + dx, c.y() + dy, c.z() + dz));
    cell_ = c;
    cached_ = true;
  }
  for (const Range& r : near_)
    for (uint32_t k = r.begin; k < r.begin + r.count; ++k)
      if (!fn(grid_.order_[k])) return;
}

bool PointGrid::Searcher::HasNeighbor(const Eigen::Vector3d& p, double radius_m) {
  const double r2 = radius_m * radius_m;
  const Points& points = *grid_.points_;
  bool found = false;
  ForEachNear(p, [&](uint32_t i) {
    if ((points[i] - p).squaredNorm() <= r2) found = true;
    return !found;
  });
  return found;
}

void PointGrid::Searcher::NeighborsUnordered(const Eigen::Vector3d& p, double radius_m,
                                             std::vector<uint32_t>& out) {
  out.clear();
  const double r2 = radius_m * radius_m;
  const Points& points = *grid_.points_;
  ForEachNear(p, [&](uint32_t i) {
    if ((points[i] - p).squaredNorm() <= r2) out.push_back(i);
    return true;
  });
}

void PointGrid::Searcher::Neighbors(const Eigen::Vector3d& p, double radius_m,
                                    std::vector<uint32_t>& out) {
  NeighborsUnordered(p, radius_m, out);
  std::sort(out.begin(), out.end());
}

size_t PointGrid::Searcher::CountNeighbors(const Eigen::Vector3d& p, double radius_m,
                                           size_t stop_at) {
  const double r2 = radius_m * radius_m;
  const Points& points = *grid_.points_;
  size_t n = 0;
  ForEachNear(p, [&](uint32_t i) {
    if ((points[i] - p).squaredNorm() <= r2) ++n;
    return n < stop_at;
  });
  return n;
}

bool PointGrid::HasNeighbor(const Eigen::Vector3d& p, double radius_m) const {
  return Searcher(*this).HasNeighbor(p, radius_m);
}

void PointGrid::NeighborsUnordered(const Eigen::Vector3d& p, double radius_m,
                                   std::vector<uint32_t>& out) const {
  Searcher(*this).NeighborsUnordered(p, radius_m, out);
}

void PointGrid::Neighbors(const Eigen::Vector3d& p, double radius_m,
                          std::vector<uint32_t>& out) const {
  Searcher(*this).Neighbors(p, radius_m, out);
}

size_t PointGrid::CountNeighbors(const Eigen::Vector3d& p, double radius_m, size_t stop_at) const {
  return Searcher(*this).CountNeighbors(p, radius_m, stop_at);
}

double Overlap(const Points& u, const PointGrid& v_grid, double radius_m) {
  if (u.empty() || v_grid.empty()) return 0.0;
  PointGrid::Searcher near(v_grid);
  size_t hits = 0;
  for (const auto& p : u) hits += near.HasNeighbor(p, radius_m);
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

namespace {

constexpr int kNoise = -1;

// Whether each point has at least `min_points` points (itself included) within eps.
std::vector<uint8_t> CorePoints(const Points& points, PointGrid::Searcher& near, double eps_m,
                                size_t min_points) {
  std::vector<uint8_t> core(points.size(), 0);
  for (size_t i = 0; i < points.size(); ++i)
    core[i] = near.CountNeighbors(points[i], eps_m, min_points) >= min_points;
  return core;
}

// The core points grouped by cells of side eps / sqrt(3), keyed like PointGrid's (relative to
// the first point): any two points of a cell are within eps.
struct CoreCells {
  struct Cell {
    uint32_t begin, end;  // into keyed
    Eigen::Array3i ijk;
  };
  double side = 0;
  std::vector<std::pair<uint64_t, uint32_t>> keyed;  // (cell key, point), sorted
  std::vector<Cell> cells;
  std::unordered_map<uint64_t, uint32_t> index;  // cell key -> position in cells
};

CoreCells GroupCoreCells(const Points& points, const std::vector<uint8_t>& core, double eps_m) {
  CoreCells c;
  c.side = eps_m / std::sqrt(3.0) * (1 - 1e-9);  // cell diagonal strictly < eps
  const Eigen::Vector3d origin = points.front();
  const auto cell_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - origin) / c.side;
    return Eigen::Array3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                          static_cast<int>(std::floor(q.z())));
  };
  for (size_t i = 0; i < points.size(); ++i)
    if (core[i]) {
      const Eigen::Array3i ijk = cell_of(points[i]);
      c.keyed.emplace_back(CellKey(ijk.x(), ijk.y(), ijk.z()), static_cast<uint32_t>(i));
    }
  std::sort(c.keyed.begin(), c.keyed.end());
  for (size_t i = 0; i < c.keyed.size();) {
    size_t j = i;
    while (j < c.keyed.size() && c.keyed[j].first == c.keyed[i].first) ++j;
    c.index[c.keyed[i].first] = static_cast<uint32_t>(c.cells.size());
    c.cells.push_back(
        {static_cast<uint32_t>(i), static_cast<uint32_t>(j), cell_of(points[c.keyed[i].second])});
    i = j;
  }
  return c;
}

// Union-find roots of the cells: two cells (up to 2 apart per axis) join when some pair of their
// core points is within eps.
std::vector<uint32_t> JoinCells(const Points& points, const CoreCells& c, double eps_m) {
  std::vector<uint32_t> parent(c.cells.size());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const double eps2 = eps_m * eps_m;
  for (uint32_t a = 0; a < c.cells.size(); ++a)
    for (int dx = -2; dx <= 2; ++dx)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dz = -2; dz <= 2; ++dz) {
          const Eigen::Array3i o = c.cells[a].ijk + Eigen::Array3i(dx, dy, dz);
          const auto it = c.index.find(CellKey(o.x(), o.y(), o.z()));
          if (it == c.index.end() || it->second <= a) continue;  // each pair once
          const uint32_t b = it->second;
          if (find(a) == find(b)) continue;
          const Eigen::Array3d gap =
              (Eigen::Array3d(std::abs(dx), std::abs(dy), std::abs(dz)) - 1).max(0.0) * c.side;
          if ((gap * gap).sum() > eps2) continue;
          bool joined = false;
          for (uint32_t i = c.cells[a].begin; i < c.cells[a].end && !joined; ++i)
            for (uint32_t j = c.cells[b].begin; j < c.cells[b].end && !joined; ++j)
              joined =
                  (points[c.keyed[i].second] - points[c.keyed[j].second]).squaredNorm() <= eps2;
          if (joined) parent[find(a)] = find(b);
        }
  for (uint32_t x = 0; x < parent.size(); ++x) parent[x] = find(x);
  return parent;
}

// Core point labels: the components numbered by their lowest core point.
void LabelCorePoints(const CoreCells& c, const std::vector<uint32_t>& root,
                     std::vector<int>& labels) {
  std::vector<uint32_t> lowest(c.cells.size(), UINT32_MAX);
  for (const auto& [k, i] : c.keyed) {
    const uint32_t r = root[c.index.at(k)];
    lowest[r] = std::min(lowest[r], i);
  }
  std::vector<std::pair<uint32_t, uint32_t>> roots;  // (lowest core point, root)
  for (uint32_t x = 0; x < c.cells.size(); ++x)
    if (root[x] == x) roots.emplace_back(lowest[x], x);
  std::sort(roots.begin(), roots.end());
  std::vector<int> cluster_of_root(c.cells.size(), kNoise);
  for (size_t k = 0; k < roots.size(); ++k) cluster_of_root[roots[k].second] = static_cast<int>(k);
  for (const auto& [k, i] : c.keyed) labels[i] = cluster_of_root[root[c.index.at(k)]];
}

// Border points: the lowest cluster among their core neighbours.
void LabelBorderPoints(const Points& points, const std::vector<uint8_t>& core,
                       PointGrid::Searcher& near, double eps_m, std::vector<int>& labels) {
  std::vector<uint32_t> neighbors;
  for (size_t i = 0; i < points.size(); ++i) {
    if (core[i]) continue;
    near.NeighborsUnordered(points[i], eps_m, neighbors);
    int best = kNoise;
    for (uint32_t k : neighbors)
      if (core[k] && (best == kNoise || labels[k] < best)) best = labels[k];
    labels[i] = best;
  }
}

}  // namespace

// Exact DBSCAN by cells (Gunawan's grid algorithm): in cells of side eps / sqrt(3) any two points
// are within eps, so the core points of one cell belong to one cluster, and clusters are the
// connected components of cells holding core points, two cells joined when some pair of their core
// points is within eps (cells up to 2 apart per axis). Each point's core test stops at min_points
// neighbours, so dense element segments (a close-up handle: tens of thousands of points, thousands
// within eps of each) cost about N * min_points instead of N * neighbours. Labels are those of the
// textbook algorithm run in index order: clusters numbered by their lowest core point, a border
// point in the lowest-numbered cluster with a core point within eps.
std::vector<int> DbscanLabels(const Points& points, double eps_m, size_t min_points) {
  std::vector<int> labels(points.size(), kNoise);
  if (points.empty()) return labels;
  const PointGrid grid(points, eps_m);
  PointGrid::Searcher near(grid);
  const std::vector<uint8_t> core = CorePoints(points, near, eps_m, min_points);
  const CoreCells cells = GroupCoreCells(points, core, eps_m);
  LabelCorePoints(cells, JoinCells(points, cells, eps_m), labels);
  LabelBorderPoints(points, core, near, eps_m, labels);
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
  PointGrid::Searcher near_base(base_grid), near_extra(extra_grid);
  std::vector<uint8_t> accepted(extra.size(), 0);
  std::vector<uint32_t> near;
  for (size_t i = 0; i < extra.size(); ++i) {
    if (near_base.HasNeighbor(extra[i], radius_m)) continue;
    near_extra.Neighbors(extra[i], radius_m, near);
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
  PointGrid::Searcher near(grid);
  Points out;
  for (const auto& p : points)
    if (near.CountNeighbors(p, radius_m, min_neighbors + 1) >= min_neighbors + 1) out.push_back(p);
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
