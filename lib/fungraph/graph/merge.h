#pragma once
// Node creation decisions (paper Sec. III-C, Node Creation) as pure functions: they read a
// segment and candidate nodes and say where the segment goes; the builder applies the decision.
//   objects:  boxes within the overlap radius, semantic >= theta_sem and S(u, v) >= theta_geo
//             (cheapest test first); the candidate with the highest S + semantic wins (ties: the
//             lower candidate index); none -> a new node.
//   elements: S(u, v) >= theta_geo2 against the element nodes of the parent object; the segment
//             joins EVERY candidate that passes; none -> a new element node.
//   batch:    pairs of nodes that pass the same tests are grouped (transitively); each group
//             merges into its lowest index; an element group survives in the node that
//             ChooseElementSurvivor picks.

#include <Eigen/Geometry>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "fungraph/graph/options.h"
#include "fungraph/graph/point_ops.h"

namespace fungraph::graph {

// The overlap index of a view's points: a segment's own grid, or one a node builds on first use,
// so that the box and semantic tests reject most candidates before any grid is built.
class GridRef {
 public:
  GridRef(const PointGrid* fixed = nullptr) : fixed_(fixed) {}  // NOLINT: a grid converts
  explicit GridRef(std::function<const PointGrid&()> build) : build_(std::move(build)) {}
  const PointGrid& get() const { return fixed_ ? *fixed_ : build_(); }

 private:
  const PointGrid* fixed_ = nullptr;
  std::function<const PointGrid&()> build_;
};

// A grid of `points` built into `storage` on first use (both must outlive the reference): a
// segment whose candidates all fail the box and semantic tests never builds one.
inline GridRef LazyGridRef(const Points& points, double cell_m, std::optional<PointGrid>& storage) {
  return GridRef([&points, cell_m, &storage]() -> const PointGrid& {
    if (!storage) storage.emplace(points, cell_m);
    return *storage;
  });
}

// What a merge test needs to know about a segment or a node. `grid` indexes `points` with a
// cell of at least the overlap radius.
struct MergeView {
  const Points* points = nullptr;
  GridRef grid;
  Eigen::AlignedBox3d bbox_m;
  std::span<const float> feature;
  std::string label;
};

// Which nodes' boxes may touch a box: a uniform grid of cells over the node boxes, so that
// finding a segment's merge candidates costs what its neighbourhood holds, not the node count.
// A query returns every node whose box touches the query box grown by the margin (as
// BoxesTouch decides), and maybe a few more; callers still run their exact tests on them.
class NodeBoxIndex {
 public:
  explicit NodeBoxIndex(double cell_m = 1.0) : cell_m_(cell_m) {}
  // Node `node`'s box is now `box`; an empty box removes the node.
  void Set(int node, const Eigen::AlignedBox3d& box);
  void Clear();
  // Candidate nodes for `box` grown by `margin_m`, ascending and distinct, into `out` (cleared
  // first; its capacity is reused).
  void Query(const Eigen::AlignedBox3d& box, double margin_m, std::vector<int>& out) const;

 private:
  // A box over more cells than this is kept in `large_` and returned by every query.
  static constexpr int64_t kMaxCellsPerBox = 4096;
  struct CellRange {
    Eigen::Array3i lo = Eigen::Array3i::Zero(), hi = Eigen::Array3i::Constant(-1);  // inclusive
    bool in_cells = false, in_large = false;
  };
  CellRange RangeOf(const Eigen::AlignedBox3d& box, double grow_m) const;
  static uint64_t Key(int x, int y, int z);
  void Remove(int node);

  double cell_m_;
  std::unordered_map<uint64_t, std::vector<int>> cells_;
  std::vector<int> large_;
  std::vector<CellRange> ranges_;  // by node
};

struct ObjectMergeDecision {
  int candidate_idx = -1;  // -1: create a new node
  double geometric = 0;    // S of the chosen candidate
  double semantic = 0;
};

// S(u, v) of two views (0 when their boxes, grown by the radius, do not touch) when it is at
// least `min_similarity`, else nullopt (GeometricSimilarityAtLeast).
std::optional<double> ViewGeometricSimilarityAtLeast(const MergeView& u, const MergeView& v,
                                                     double radius_m, double min_similarity);

ObjectMergeDecision DecideObjectMerge(const MergeView& segment,
                                      const std::vector<MergeView>& candidates,
                                      const ObjectMergeOptions& options);

// Candidate indices (ascending) the element segment merges into; empty: a new node.
std::vector<int> DecideElementMerge(const MergeView& segment,
                                    const std::vector<MergeView>& candidates,
                                    const ElementMergeOptions& options);

// Groups of node indices to merge (each ascending, size >= 2, ordered by their first index).
std::vector<std::vector<int>> DecideObjectBatchMerge(const std::vector<MergeView>& nodes,
                                                     const ObjectMergeOptions& options);
std::vector<std::vector<int>> DecideElementBatchMerge(const std::vector<MergeView>& nodes,
                                                      const ElementMergeOptions& options);

// One element node of a batch-merge group, in group order.
struct ElementGroupMember {
  int parent = -1;  // parent object node, -1 = orphan
  int num_detections = 0;
};

// Position in `group` of the node that survives a batch merge of element nodes: the first member
// under the parent most of the group's detections chose (ties: the lower parent node; no member
// with a parent: the first orphan), so that the merged element keeps a single parent. 0 when no
// member has that parent.
size_t ChooseElementSurvivor(std::span<const ElementGroupMember> group);

// Majority label of a vote table (ties: the alphabetically first); empty for no votes.
std::string MajorityLabel(const std::map<std::string, int>& votes);

// Running mean f <- (f * n + x) / (n + 1) (paper eq. 2); an empty `f` with n == 0 becomes x.
// Features of another length than `f` are ignored (a mixed source; the vote still counts).
void UpdateRunningMean(std::vector<float>& f, int n, std::span<const float> x);

}  // namespace fungraph::graph
