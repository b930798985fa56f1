#include "fungraph/graph/kd_tree.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace fungraph::graph {
namespace {

constexpr uint32_t kLeafPoints = 16;
constexpr uint32_t kNoLeaf = UINT32_MAX;

// Squared distance, summed as nanoflann does: (dx² + dy²) + dz².
inline double SquaredDistance(double dx, double dy, double dz) {
  return dx * dx + dy * dy + dz * dz;
}

// How far `q` lies outside [lo, hi] along one axis (0 inside); max is branch-free.
inline double Gap(double q, double lo, double hi) {
  return std::max(std::max(lo - q, q - hi), 0.0);
}

// Keeps the k smallest values of `best` (ascending) with `d2` offered: insertion from the back,
// as nanoflann's result set does; once `best` is full most offers stop at the first compare.
[[gnu::always_inline]] inline void Offer(double d2, size_t k, std::vector<double>& best) {
  size_t i = best.size();
  if (i == k) {
    if (!(d2 < best[i - 1])) return;
    --i;
  } else {
    best.push_back(d2);
  }
  for (; i > 0 && best[i - 1] > d2; --i) best[i] = best[i - 1];
  best[i] = d2;
}

}  // namespace

KdTree::KdTree(const std::vector<Eigen::Vector3d>& points) {
  entries_.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    entries_.push_back({points[i], static_cast<uint32_t>(i)});
  if (entries_.empty()) return;
  nodes_.reserve(2 * (entries_.size() / kLeafPoints + 1));
  Build(0, static_cast<uint32_t>(entries_.size()));
}

uint32_t KdTree::Build(uint32_t begin, uint32_t end) {
  const auto id = static_cast<uint32_t>(nodes_.size());
  Eigen::Vector3d lo = entries_[begin].p_m, hi = entries_[begin].p_m;
  for (uint32_t i = begin + 1; i < end; ++i) {
    lo = lo.cwiseMin(entries_[i].p_m);
    hi = hi.cwiseMax(entries_[i].p_m);
  }
  nodes_.push_back(Node{lo, hi, begin, end, -1, 0, 0, 0});
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  // Leaves hold at most kLeafPoints (OfferLeaf's buffer), equal points too.
  if (end - begin <= kLeafPoints) return id;
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(entries_.begin() + begin, entries_.begin() + mid, entries_.begin() + end,
                   [axis](const Entry& a, const Entry& b) { return a.p_m[axis] < b.p_m[axis]; });
  const double split_m = entries_[mid].p_m[axis];
  const uint32_t left = Build(begin, mid);
  const uint32_t right = Build(mid, end);
  nodes_[id].axis = axis;
  nodes_[id].split_m = split_m;
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

void KdTree::NearestSquaredDistances(const Eigen::Vector3d& query_m, size_t k,
                                     std::vector<double>& out_m2) const {
  out_m2.clear();
  if (nodes_.empty() || k == 0) return;
  out_m2.reserve(k + 1);
  Search(0, kNoLeaf, query_m, k, out_m2);
}

std::vector<double> KdTree::MeanNearestDistances(size_t k) const {
  std::vector<double> mean_m(entries_.size(), 0.0);
  if (k == 0) return mean_m;
  std::vector<uint32_t> leaves;
  for (uint32_t id = 0; id < nodes_.size(); ++id)
    if (nodes_[id].axis < 0) leaves.push_back(id);
  // Each point's mean depends on nothing else, so leaves go to threads in any order.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 16),
                    [&](const tbb::blocked_range<size_t>& range) {
                      std::vector<double> best_m2;
                      best_m2.reserve(k + 1);
                      for (size_t l = range.begin(); l < range.end(); ++l)
                        MeanNearestDistancesOfLeaf(leaves[l], k, best_m2, mean_m);
                    });
  return mean_m;
}

void KdTree::MeanNearestDistancesOfLeaf(uint32_t leaf, size_t k, std::vector<double>& best_m2,
                                        std::vector<double>& mean_m) const {
  const Node& node = nodes_[leaf];
  for (uint32_t q = node.begin; q < node.end; ++q) {
    const Eigen::Vector3d& query_m = entries_[q].p_m;
    best_m2.clear();
    OfferLeaf(node, query_m, k, best_m2);
    Search(0, leaf, query_m, k, best_m2);
    double sum_m = 0;
    for (double d2 : best_m2) sum_m += std::sqrt(d2);
    mean_m[entries_[q].input_index] = sum_m / static_cast<double>(best_m2.size());
  }
}

void KdTree::OfferLeaf(const Node& leaf, const Eigen::Vector3d& query_m, size_t k,
                       std::vector<double>& best_m2) const {
  // The distances first, in a loop without branches; then the offers.
  double d2[kLeafPoints];
  const uint32_t n = leaf.end - leaf.begin;
  const Entry* e = entries_.data() + leaf.begin;
  for (uint32_t i = 0; i < n; ++i)
    d2[i] = SquaredDistance(query_m.x() - e[i].p_m.x(), query_m.y() - e[i].p_m.y(),
                            query_m.z() - e[i].p_m.z());
  for (uint32_t i = 0; i < n; ++i) Offer(d2[i], k, best_m2);
}

void KdTree::Search(uint32_t node_id, uint32_t skip, const Eigen::Vector3d& query_m, size_t k,
                    std::vector<double>& best_m2) const {
  const Node& node = nodes_[node_id];
  if (best_m2.size() == k) {
    // Each point of the box is at least the box's gap away along every axis.
    const double to_box_m2 = SquaredDistance(Gap(query_m.x(), node.lo_m.x(), node.hi_m.x()),
                                             Gap(query_m.y(), node.lo_m.y(), node.hi_m.y()),
                                             Gap(query_m.z(), node.lo_m.z(), node.hi_m.z()));
    if (!(to_box_m2 < best_m2.back())) return;
  }
  if (node.axis < 0) {
    if (node_id != skip) OfferLeaf(node, query_m, k, best_m2);
    return;
  }
  const bool left_first = query_m[node.axis] <= node.split_m;
  Search(left_first ? node.left : node.right, skip, query_m, k, best_m2);
  Search(left_first ? node.right : node.left, skip, query_m, k, best_m2);
}

}  // namespace fungraph::graph
