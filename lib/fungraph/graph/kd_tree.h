#pragma once
// Exact k-nearest-neighbour distances over a fixed point set: a KD-tree over a copy of the points
// (median splits on the widest axis, small leaves). It answers the statistical outlier filter
// with the distances Open3D's nanoflann tree finds, bit for bit: a squared distance is
// (dx*dx + dy*dy) + dz*dz, and a subtree is skipped only when the squared distance to its box,
// computed in the same order and so a lower bound of every point's in it in floating point too
// (rounding is monotonic), is no smaller than the k-th best so far.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace fungraph::graph {

class KdTree {
 public:
  explicit KdTree(const std::vector<Eigen::Vector3d>& points);

  // The min(k, size) smallest squared distances from `query_m` to the indexed points, ascending
  // (an indexed point equal to the query counts, at 0).
  void NearestSquaredDistances(const Eigen::Vector3d& query_m, size_t k,
                               std::vector<double>& out_m2) const;
  // For every indexed point, in input order: the mean of the square roots of its
  // NearestSquaredDistances (itself included), summed in ascending order as Open3D does. The
  // queries go leaf by leaf (leaves in parallel), each starting from its own leaf's points.
  std::vector<double> MeanNearestDistances(size_t k) const;

 private:
  struct Entry {
    Eigen::Vector3d p_m;
    uint32_t input_index;
  };
  struct Node {
    Eigen::Vector3d lo_m, hi_m;   // the box of its points
    uint32_t begin = 0, end = 0;  // its entries (at most kLeafPoints in a leaf)
    int axis = -1;                // -1: a leaf
    double split_m = 0;           // left child: coordinate <= split_m; right: >= split_m
    uint32_t left = 0, right = 0;
  };
  uint32_t Build(uint32_t begin, uint32_t end);
  // MeanNearestDistances for the points of one leaf.
  void MeanNearestDistancesOfLeaf(uint32_t leaf, size_t k, std::vector<double>& best_m2,
                                  std::vector<double>& mean_m) const;
  // Offers the leaf's points to `best_m2`.
  void OfferLeaf(const Node& leaf, const Eigen::Vector3d& query_m, size_t k,
                 std::vector<double>& best_m2) const;
  // Offers the points of the node's subtree, but for leaf `skip`, to `best_m2` (the k smallest so
  // far, ascending).
  void Search(uint32_t node, uint32_t skip, const Eigen::Vector3d& query_m, size_t k,
              std::vector<double>& best_m2) const;

  std::vector<Entry> entries_;  // the points, reordered into the tree's leaves
  std::vector<Node> nodes_;
};

}  // namespace fungraph::graph
