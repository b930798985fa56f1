#include "fungraph/graph/point_ops.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "fungraph/graph/kd_tree.h"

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

// floor(x) as an integer, without libm's call: truncation, one lower when it rounded up.
inline int64_t FloorInt(double x) {
  const auto t = static_cast<int64_t>(x);
  return t - (static_cast<double>(t) > x);
}

// The cell of coordinates in cell units.
Eigen::Array3i FloorCell(const Eigen::Array3d& q) {
  return {static_cast<int>(FloorInt(q.x())), static_cast<int>(FloorInt(q.y())),
          static_cast<int>(FloorInt(q.z()))};
}

}  // namespace

inline PointGrid::Range PointGrid::Find(uint64_t key) const {
  const uint32_t id = cells_.Find(key);
  return id == CellIds::kNone ? Range{} : ranges_[id];
}

inline uint64_t PointGrid::Key(int64_t x, int64_t y, int64_t z) const { return CellKey(x, y, z); }

inline Eigen::Array3d PointGrid::InCells(const Eigen::Vector3d& p) const {
  return ((p - origin_m_) / cell_m_).array();
}

inline Eigen::Array3i PointGrid::CellOf(const Eigen::Vector3d& p) const {
  return FloorCell(InCells(p));
}

PointGrid::PointGrid(const Points& points, double cell_m) : points_(&points), cell_m_(cell_m) {
  if (points.empty()) return;
  origin_m_ = points.front();
  // Each point's cell, then a counting sort by cell: a cell's points stay ascending.
  cells_ = CellIds(points.size() / 8);
  std::vector<uint32_t> cell_of_point(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Array3i c = CellOf(points[i]);
    const uint32_t id = cells_.Insert(Key(c.x(), c.y(), c.z()));
    if (id == ranges_.size()) ranges_.emplace_back();
    ++ranges_[id].count;
    cell_of_point[i] = id;
  }
  uint32_t begin = 0;
  for (Range& r : ranges_) {
    r.begin = begin;
    begin += r.count;
    r.count = 0;
  }
  order_.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    Range& r = ranges_[cell_of_point[i]];
    order_[r.begin + r.count++] = static_cast<uint32_t>(i);
  }
}

namespace {

// The offsets of the 27 cells in Searcher::near_ order: the cell itself, then (dx, dy, dz).
std::array<Eigen::Array3i, 27> NearOffsets() {
  std::array<Eigen::Array3i, 27> out;
  out[0] = Eigen::Array3i::Zero();
  size_t k = 1;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz)
        if (dx || dy || dz) out[k++] = Eigen::Array3i(dx, dy, dz);
  return out;
}

}  // namespace

template <class Fn>
void PointGrid::Searcher::ForEachNear(const Eigen::Vector3d& p, double radius_m, Fn&& fn) {
  static const std::array<Eigen::Array3i, 27> kOffsets = NearOffsets();
  if (grid_.empty() || !p.allFinite()) return;
  // Still in the last query's cell (lo <= q < lo + 1 per axis): no floors, and the cells looked
  // up for it are known. A cell is looked up when a query first needs it: one that stops in its
  // own cell (most any-neighbour tests in a dense cloud) makes one lookup, not 27.
  const Eigen::Array3d q = grid_.InCells(p);
  if (!cached_ || !(q >= cell_lo_).all() || !(q < cell_lo_ + 1).all()) {
    cell_ = FloorCell(q);
    cell_lo_ = cell_.cast<double>();
    looked_up_ = 0;
    cached_ = true;
  }
  // A neighbour cell farther than the radius cannot hold a neighbour: its gap to p (in cells) is
  // the distance to the shared faces on the axes where it is offset. The reach is a micro-cell
  // wider than the radius, far above the rounding of q.
  const Eigen::Array3d f = q - cell_lo_;  // in [0, 1)
  const Eigen::Array3d below = f * f, above = (1 - f) * (1 - f);
  const double reach = radius_m / grid_.cell_m_ + 1e-6, reach2 = reach * reach;
  // The query's own cell first: in dense clouds it holds most neighbours, so any-neighbour and
  // count-up-to tests stop sooner (their answers do not depend on the visit order).
  for (size_t k = 0; k < near_.size(); ++k) {
    const Eigen::Array3i& o = kOffsets[k];
    if (k > 0) {
      double gap2 = 0;
      for (int a = 0; a < 3; ++a) gap2 += o[a] < 0 ? below[a] : o[a] > 0 ? above[a] : 0.0;
      if (gap2 > reach2) continue;
    }
    const uint32_t bit = uint32_t{1} << k;
    if (!(looked_up_ & bit)) {
      const Eigen::Array3i c = cell_ + o;
      near_[k] = grid_.Find(grid_.Key(c.x(), c.y(), c.z()));
      looked_up_ |= bit;
    }
    const Range& r = near_[k];
    for (uint32_t i = r.begin; i < r.begin + r.count; ++i)
      if (!fn(grid_.order_[i])) return;
  }
}

bool PointGrid::Searcher::HasNeighbor(const Eigen::Vector3d& p, double radius_m) {
  if (grid_.empty()) return false;
  const double r2 = radius_m * radius_m;
  const Points& points = *grid_.points_;
  // The last query's neighbour is often this one's too: a segment's points come in image order.
  if (last_hit_ < points.size() && (points[last_hit_] - p).squaredNorm() <= r2) return true;
  bool found = false;
  ForEachNear(p, radius_m, [&](uint32_t i) {
    if ((points[i] - p).squaredNorm() <= r2) {
      found = true;
      last_hit_ = i;
    }
    return !found;
  });
  return found;
}

void PointGrid::Searcher::NeighborsUnordered(const Eigen::Vector3d& p, double radius_m,
                                             std::vector<uint32_t>& out) {
  out.clear();
  const double r2 = radius_m * radius_m;
  const Points& points = *grid_.points_;
  ForEachNear(p, radius_m, [&](uint32_t i) {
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
  ForEachNear(p, radius_m, [&](uint32_t i) {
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

// The fewest hits h of n with h / n >= min_overlap, as Overlap computes it (n + 1: none).
size_t HitsNeeded(size_t n, double min_overlap) {
  if (std::isnan(min_overlap)) return n + 1;
  const double guess = std::floor(std::clamp(min_overlap, 0.0, 1.0) * static_cast<double>(n));
  size_t h = guess >= 2 ? static_cast<size_t>(guess) - 2 : 0;
  while (h <= n && static_cast<double>(h) / static_cast<double>(n) < min_overlap) ++h;
  return h;
}

}  // namespace

std::optional<double> OverlapAtLeast(const Points& u, const IndexedPoints& v, double radius_m,
                                     double min_overlap) {
  if (u.empty() || v.grid.empty()) {
    if (0.0 >= min_overlap) return 0.0;
    return std::nullopt;
  }
  const size_t n = u.size(), needed = HitsNeeded(n, min_overlap);
  if (needed > n) return std::nullopt;
  // A point farther than the radius from the box on some axis has no neighbour in v; the
  // micrometre keeps rounding of the grown box on the safe side.
  const Eigen::Array3d lo = v.box_m.min().array() - (radius_m + 1e-6),
                       hi = v.box_m.max().array() + (radius_m + 1e-6);
  PointGrid::Searcher near(v.grid);
  size_t hits = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Array3d p = u[i].array();
    if ((p >= lo).all() && (p <= hi).all() && near.HasNeighbor(u[i], radius_m))
      ++hits;
    else if (hits + (n - i - 1) < needed)
      return std::nullopt;
  }
  return static_cast<double>(hits) / static_cast<double>(n);
}

std::optional<double> GeometricSimilarityAtLeast(const IndexedPoints& u, const IndexedPoints& v,
                                                 double radius_m, double min_similarity) {
  const std::optional<double> uv = OverlapAtLeast(u.points, v, radius_m, min_similarity);
  const std::optional<double> vu = OverlapAtLeast(v.points, u, radius_m, min_similarity);
  if (uv && vu) return std::max(*uv, *vu);
  return uv ? uv : vu;
}

namespace {

constexpr int kNoise = -1;

// The points grouped by cells of side eps / sqrt(3), keyed like PointGrid's (relative to the
// first point): any two points of a cell are within eps.
struct EpsCells {
  double side = 0;
  CellIds ids;
  std::vector<uint32_t> cell_of_point;
  std::vector<Eigen::Array3i> ijk;  // per cell
  std::vector<uint32_t> count;      // per cell: its points
};

EpsCells GroupByEpsCells(const Points& points, double eps_m) {
  EpsCells c;
  c.side = eps_m / std::sqrt(3.0) * (1 - 1e-9);  // cell diagonal strictly < eps
  c.ids = CellIds(points.size() / 8);
  c.cell_of_point.resize(points.size());
  const Eigen::Vector3d origin = points.front();
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {  // never a core point, in no cell
      c.cell_of_point[i] = CellIds::kNone;
      continue;
    }
    const Eigen::Vector3d q = (points[i] - origin) / c.side;
    const Eigen::Array3i ijk = FloorCell(q.array());
    const uint32_t id = c.ids.Insert(CellKey(ijk.x(), ijk.y(), ijk.z()));
    if (id == c.ijk.size()) {
      c.ijk.push_back(ijk);
      c.count.push_back(0);
    }
    ++c.count[id];
    c.cell_of_point[i] = id;
  }
  return c;
}

// The grid for neighbour counts, built on first use: dense segments may never need it.
class LazySearcher {
 public:
  LazySearcher(const Points& points, double cell_m) : points_(points), cell_m_(cell_m) {}
  PointGrid::Searcher& operator()() {
    if (!near_) {
      grid_.emplace(points_, cell_m_);
      near_.emplace(*grid_);
    }
    return *near_;
  }

 private:
  const Points& points_;
  double cell_m_;
  std::optional<PointGrid> grid_;
  std::optional<PointGrid::Searcher> near_;
};

// Whether each point has at least `min_points` points (itself included) within eps. A cell that
// holds min_points points makes all of them core without a query.
std::vector<uint8_t> CorePoints(const Points& points, const EpsCells& cells, LazySearcher& near,
                                double eps_m, size_t min_points) {
  std::vector<uint8_t> core(points.size(), 0);
  for (size_t i = 0; i < points.size(); ++i) {
    const uint32_t cell = cells.cell_of_point[i];
    core[i] = cell != CellIds::kNone &&
              (cells.count[cell] >= min_points ||
               near().CountNeighbors(points[i], eps_m, min_points) >= min_points);
  }
  return core;
}

// The core points of each cell, ascending: cell k's are members[begin[k] .. begin[k + 1]).
struct CoreMembers {
  std::vector<uint32_t> begin;
  std::vector<uint32_t> members;
  bool Any(uint32_t cell) const { return begin[cell + 1] > begin[cell]; }
};

CoreMembers GroupCorePoints(const EpsCells& cells, const std::vector<uint8_t>& core) {
  CoreMembers m;
  m.begin.assign(cells.ijk.size() + 1, 0);
  for (size_t i = 0; i < core.size(); ++i)
    if (core[i]) ++m.begin[cells.cell_of_point[i] + 1];
  for (size_t k = 1; k < m.begin.size(); ++k) m.begin[k] += m.begin[k - 1];
  m.members.resize(m.begin.back());
  std::vector<uint32_t> next(m.begin.begin(), m.begin.end() - 1);
  for (size_t i = 0; i < core.size(); ++i)
    if (core[i]) m.members[next[cells.cell_of_point[i]]++] = static_cast<uint32_t>(i);
  return m;
}

// The 62 offsets of the 5x5x5 block that come after (0, 0, 0) in (dx, dy, dz) order: each pair
// of cells up to 2 apart per axis is met once. Cells 3 apart on an axis are more than eps apart
// (2 sides = 1.15 eps).
std::vector<Eigen::Array3i> ForwardOffsets() {
  std::vector<Eigen::Array3i> out;
  for (int dx = 0; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz)
        if (dx > 0 || dy > 0 || (dy == 0 && dz > 0)) out.emplace_back(dx, dy, dz);
  return out;
}

// Union-find roots of the cells: two cells holding core points join when some pair of their
// core points is within eps. The components do not depend on the order of the unions.
std::vector<uint32_t> JoinCells(const Points& points, const EpsCells& cells,
                                const CoreMembers& core, double eps_m) {
  static const std::vector<Eigen::Array3i> kOffsets = ForwardOffsets();
  std::vector<uint32_t> parent(cells.ijk.size());
  std::iota(parent.begin(), parent.end(), 0u);
  const auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const double eps2 = eps_m * eps_m;
  for (uint32_t a = 0; a < cells.ijk.size(); ++a) {
    if (!core.Any(a)) continue;
    for (const Eigen::Array3i& d : kOffsets) {
      const Eigen::Array3i o = cells.ijk[a] + d;
      const uint32_t b = cells.ids.Find(CellKey(o.x(), o.y(), o.z()));
      if (b == CellIds::kNone || !core.Any(b) || find(a) == find(b)) continue;
      bool joined = false;
      for (uint32_t i = core.begin[a]; i < core.begin[a + 1] && !joined; ++i)
        for (uint32_t j = core.begin[b]; j < core.begin[b + 1] && !joined; ++j)
          joined = (points[core.members[i]] - points[core.members[j]]).squaredNorm() <= eps2;
      if (joined) parent[find(a)] = find(b);
    }
  }
  for (uint32_t x = 0; x < parent.size(); ++x) parent[x] = find(x);
  return parent;
}

// Core point labels: the components numbered by their lowest core point.
void LabelCorePoints(const EpsCells& cells, const std::vector<uint8_t>& core,
                     const std::vector<uint32_t>& root, std::vector<int>& labels) {
  std::vector<int> cluster_of_root(cells.ijk.size(), kNoise);
  int next = 0;
  for (size_t i = 0; i < core.size(); ++i) {
    if (!core[i]) continue;
    int& cluster = cluster_of_root[root[cells.cell_of_point[i]]];
    if (cluster == kNoise) cluster = next++;
    labels[i] = cluster;
  }
}

// Border points: the lowest cluster among their core neighbours.
void LabelBorderPoints(const Points& points, const std::vector<uint8_t>& core, LazySearcher& near,
                       double eps_m, std::vector<int>& labels) {
  std::vector<uint32_t> neighbors;
  for (size_t i = 0; i < points.size(); ++i) {
    if (core[i]) continue;
    near().NeighborsUnordered(points[i], eps_m, neighbors);
    int best = kNoise;
    for (uint32_t k : neighbors)
      if (core[k] && (best == kNoise || labels[k] < best)) best = labels[k];
    labels[i] = best;
  }
}

}  // namespace

// Exact DBSCAN by cells (Gunawan's grid algorithm): in cells of side eps / sqrt(3) any two points
// are within eps, so the core points of one cell belong to one cluster (and a cell holding
// min_points points holds only core points), and clusters are the connected components of cells
// holding core points, two cells joined when some pair of their core points is within eps (cells
// up to 2 apart per axis). Each remaining point's core test stops at min_points neighbours, so
// dense element segments (a close-up handle: tens of thousands of points, thousands within eps of
// each) cost about N * min_points instead of N * neighbours. Labels are those of the textbook
// algorithm run in index order: clusters numbered by their lowest core point, a border point in
// the lowest-numbered cluster with a core point within eps.
std::vector<int> DbscanLabels(const Points& points, double eps_m, size_t min_points) {
  std::vector<int> labels(points.size(), kNoise);
  if (points.empty()) return labels;
  LazySearcher near(points, eps_m);
  const EpsCells cells = GroupByEpsCells(points, eps_m);
  const std::vector<uint8_t> core = CorePoints(points, cells, near, eps_m, min_points);
  const CoreMembers members = GroupCorePoints(cells, core);
  LabelCorePoints(cells, core, JoinCells(points, cells, members, eps_m), labels);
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

void VoxelAccumulator::AddPending() {
  if (num_pending_ == 0) return;
  if (sums_.empty()) origin_m_ = pending_[0];  // voxels are counted from the first point
  std::array<Eigen::Array3d, kBatch> q;
  for (size_t i = 0; i < num_pending_; ++i) q[i] = ((pending_[i] - origin_m_) / voxel_m_).array();
  for (size_t i = 0; i < num_pending_; ++i) {
    // Points in image order mostly stay in the last point's voxel (lo <= q < lo + 1 per axis):
    // no floors and no table lookup for them.
    if (!(q[i] >= last_lo_).all() || !(q[i] < last_lo_ + 1).all()) {
      const Eigen::Array<int64_t, 3, 1> v(FloorInt(q[i].x()), FloorInt(q[i].y()),
                                          FloorInt(q[i].z()));
      last_lo_ = v.cast<double>();
      last_id_ = voxels_.Insert(CellKey(v.x(), v.y(), v.z()));
    }
    const Eigen::Vector3d& p = pending_[i];
    if (last_id_ == sums_.size()) {
      sums_.push_back(p);
      counts_.push_back(1);
    } else {
      sums_[last_id_] += p;
      ++counts_[last_id_];
    }
  }
  num_pending_ = 0;
}

Points VoxelAccumulator::Means() {
  AddPending();
  Points out(sums_.size());
  for (size_t i = 0; i < sums_.size(); ++i) out[i] = sums_[i] / counts_[i];
  return out;
}

Points VoxelDownsample(const Points& points, double voxel_m) {
  if (points.empty() || voxel_m <= 0) return points;
  VoxelAccumulator voxels(voxel_m, points.size());
  for (const auto& p : points) voxels.Add(p);
  return voxels.Means();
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
  // Most points have a base neighbour: the grid of `extra` is built only when one has none.
  PointGrid::Searcher near_base(base_grid);
  LazySearcher near_extra(extra, radius_m);
  std::vector<uint8_t> accepted(extra.size(), 0);
  std::vector<uint32_t> near;
  for (size_t i = 0; i < extra.size(); ++i) {
    if (near_base.HasNeighbor(extra[i], radius_m)) continue;
    near_extra().Neighbors(extra[i], radius_m, near);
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
  // Open3D 0.16's filter, step for step: a point's mean distance sums the square roots of its k
  // nearest squared distances (itself included) in ascending order; the cloud's mean and
  // standard deviation (n - 1) skip the points whose mean is 0 but count them in n, and those
  // points are dropped with the ones at or above the threshold.
  const std::vector<double> mean_distance_m = KdTree(points).MeanNearestDistances(k);
  const auto n = static_cast<double>(points.size());
  double cloud_mean_m = 0;
  for (double d : mean_distance_m)
    if (d > 0) cloud_mean_m += d;
  cloud_mean_m /= n;
  double squares_m2 = 0;
  for (double d : mean_distance_m)
    if (d > 0) squares_m2 += (d - cloud_mean_m) * (d - cloud_mean_m);
  const double threshold_m = cloud_mean_m + std_ratio * std::sqrt(squares_m2 / (n - 1));
  Points out;
  for (size_t i = 0; i < points.size(); ++i)
    if (mean_distance_m[i] > 0 && mean_distance_m[i] < threshold_m) out.push_back(points[i]);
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
