#pragma once
// Point-set operations of the graph builder, written for determinism and speed: a uniform-grid
// neighbour index, the overlap measure of the merge tests, grid DBSCAN, voxel downsampling,
// redundant-point removal and outlier filters. Results depend only on the input order, never on
// thread scheduling or hash-map iteration order.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <unordered_map>
#include <vector>

#include "fungraph/graph/cell_ids.h"

namespace fungraph::graph {

using Points = std::vector<Eigen::Vector3d>;

// Uniform grid over a point set for fixed-radius queries (cell size = query radius, so a query
// visits the 27 cells around the point).
class PointGrid {
  struct Range {
    uint32_t begin = 0, count = 0;
  };

 public:
  PointGrid() = default;
  PointGrid(const Points& points, double cell_m);

  bool empty() const { return points_ == nullptr || points_->empty(); }
  double cell_m() const { return cell_m_; }
  // True when some indexed point lies within `radius_m` (<= cell_m) of `p`.
  bool HasNeighbor(const Eigen::Vector3d& p, double radius_m) const;
  // Indices of indexed points within `radius_m` (<= cell_m) of `p`, ascending.
  void Neighbors(const Eigen::Vector3d& p, double radius_m, std::vector<uint32_t>& out) const;
  // The same set in grid-visit order (deterministic, unsorted; the query's cell first): for
  // callers whose result does not depend on the order, such as DBSCAN's border labels.
  void NeighborsUnordered(const Eigen::Vector3d& p, double radius_m,
                          std::vector<uint32_t>& out) const;
  // Number of indexed points within `radius_m`, stopping early once `stop_at` is reached.
  size_t CountNeighbors(const Eigen::Vector3d& p, double radius_m, size_t stop_at) const;

  // The same queries for one thread, keeping the cells around the last query's cell that it
  // looked up: the points of one segment come in image order, so consecutive queries mostly
  // stay in a cell and skip the hash lookups. Results and visit order are the grid's own.
  class Searcher {
   public:
    explicit Searcher(const PointGrid& grid) : grid_(grid) {}
    bool HasNeighbor(const Eigen::Vector3d& p, double radius_m);
    void Neighbors(const Eigen::Vector3d& p, double radius_m, std::vector<uint32_t>& out);
    void NeighborsUnordered(const Eigen::Vector3d& p, double radius_m, std::vector<uint32_t>& out);
    size_t CountNeighbors(const Eigen::Vector3d& p, double radius_m, size_t stop_at);

   private:
    // fn(index) for the points of the cells within radius_m of p, until fn returns false.
    template <class Fn>
    void ForEachNear(const Eigen::Vector3d& p, double radius_m, Fn&& fn);

    const PointGrid& grid_;
    bool cached_ = false;
    Eigen::Array3i cell_ = Eigen::Array3i::Zero();     // the cached cell
    Eigen::Array3d cell_lo_ = Eigen::Array3d::Zero();  // the same, as doubles
    std::array<Range, 27> near_{};    // that cell, then the 26 around it in (dx, dy, dz) order
    uint32_t looked_up_ = 0;          // bit k: near_[k] holds cell k's range
    uint32_t last_hit_ = UINT32_MAX;  // HasNeighbor's last neighbour found, tried first
  };

 private:
  uint64_t Key(int64_t x, int64_t y, int64_t z) const;
  Eigen::Array3d InCells(const Eigen::Vector3d& p) const;  // (p - origin) / cell, per axis
  Eigen::Array3i CellOf(const Eigen::Vector3d& p) const;
  // The points of cell `key` (count 0 when the cell is empty).
  Range Find(uint64_t key) const;

  const Points* points_ = nullptr;
  double cell_m_ = 1;
  Eigen::Vector3d origin_m_ = Eigen::Vector3d::Zero();
  std::vector<uint32_t> order_;  // point indices grouped by cell, ascending within a cell
  CellIds cells_;                // occupied cells, numbered in order of first occurrence
  std::vector<Range> ranges_;    // per cell id: its points in order_
};

// Fraction of `u`'s points that lie within `radius_m` of some point of `v` (0 for an empty `u`).
// `v_grid` indexes `v` with cell >= radius_m.
double Overlap(const Points& u, const PointGrid& v_grid, double radius_m);
double Overlap(const Points& u, const Points& v, double radius_m);
// S(u, v) = max(overlap(u, v), overlap(v, u)) (paper eq. 1).
double GeometricSimilarity(const Points& u, const PointGrid& u_grid, const Points& v,
                           const PointGrid& v_grid, double radius_m);

// A point set with its grid and its bounds (Bounds(points) or a box holding them).
struct IndexedPoints {
  const Points& points;
  const PointGrid& grid;
  const Eigen::AlignedBox3d& box_m;
};
// Overlap(u, v) when it is at least `min_overlap`, else nullopt; the same decisions, found
// sooner: u's points outside v's box grown by the radius are misses without a grid query, and
// counting stops once the points left cannot bring the overlap to min_overlap.
std::optional<double> OverlapAtLeast(const Points& u, const IndexedPoints& v, double radius_m,
                                     double min_overlap);
// GeometricSimilarity(u, v) when it is at least `min_similarity`, else nullopt: when one
// direction cannot reach it, the other alone decides, and S is that one's value.
std::optional<double> GeometricSimilarityAtLeast(const IndexedPoints& u, const IndexedPoints& v,
                                                 double radius_m, double min_similarity);

// DBSCAN labels (-1 = noise, clusters 0, 1, ... numbered by their lowest point index). A point is
// a core point when at least `min_points` points (itself included) lie within `eps_m`.
std::vector<int> DbscanLabels(const Points& points, double eps_m, size_t min_points);
// The points of the largest DBSCAN cluster (ties: the lower cluster id), in input order. Empty
// when every point is noise.
Points LargestCluster(const Points& points, double eps_m, size_t min_points);

// One point per occupied voxel (the mean of its points), voxels in order of first occurrence.
Points VoxelDownsample(const Points& points, double voxel_m);
// VoxelDownsample one point at a time, without holding the points: Means() after adding a
// sequence is VoxelDownsample of it (voxels from the first point added), bit for bit.
class VoxelAccumulator {
 public:
  explicit VoxelAccumulator(double voxel_m, size_t expected_points = 0)
      : voxel_m_(voxel_m), voxels_(expected_points / 8) {}
  // Points wait in a small batch: their voxel coordinates are divided out together, so the
  // divisions overlap instead of each waiting for the one before.
  void Add(const Eigen::Vector3d& p) {
    pending_[num_pending_++] = p;
    if (num_pending_ == kBatch) AddPending();
  }
  Points Means();

 private:
  static constexpr size_t kBatch = 32;
  void AddPending();

  std::array<Eigen::Vector3d, kBatch> pending_;
  size_t num_pending_ = 0;
  double voxel_m_;
  Eigen::Vector3d origin_m_ = Eigen::Vector3d::Zero();
  CellIds voxels_;
  // The last point's voxel (lower corner in voxel units; NaN: none yet) and its id.
  Eigen::Array3d last_lo_ = Eigen::Array3d::Constant(std::numeric_limits<double>::quiet_NaN());
  uint32_t last_id_ = 0;
  std::vector<Eigen::Vector3d> sums_;
  std::vector<uint32_t> counts_;
};
// Appends to `base` the points of `extra` farther than `radius_m` from every point already in
// `base` (and from the ones appended before them): a union without redundant points.
void AppendNonRedundant(Points& base, const Points& extra, double radius_m);
// Same, with `base_grid` already indexing `base` (cell >= radius_m); the grid is stale afterwards.
void AppendNonRedundant(Points& base, const PointGrid& base_grid, const Points& extra,
                        double radius_m);

// Keeps the points with at least `min_neighbors` other points within `radius_m`.
Points RemoveRadiusOutliers(const Points& points, double radius_m, size_t min_neighbors);
// Keeps the points whose mean distance to their `k` nearest neighbours (themselves included) is
// above 0 and below mean + std_ratio * stddev over the cloud: Open3D 0.16's statistical filter,
// the same points kept. Clouds of at most k points are kept whole.
Points RemoveStatisticalOutliers(const Points& points, size_t k, double std_ratio);

// Axis-aligned bounds and mean of a point set (empty box / zero for no points).
Eigen::AlignedBox3d Bounds(const Points& points);
Eigen::Vector3d Mean(const Points& points);

}  // namespace fungraph::graph
