#pragma once
// Node creation decisions (paper Sec. III-C, Node Creation) as pure functions: they read a
// segment and candidate nodes and say where the segment goes; the builder applies the decision.
//   objects:  S(u, v) >= theta_geo and semantic >= theta_sem; the candidate with the highest
//             S + semantic wins (ties: the lower candidate index); none -> a new node.
//   elements: S(u, v) >= theta_geo2 against the element nodes of the parent object; the segment
//             joins EVERY candidate that passes; none -> a new element node.
//   batch:    pairs of nodes that pass the same tests are grouped (transitively); each group
//             merges into its lowest index.

#include <Eigen/Geometry>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "fungraph/graph/options.h"
#include "fungraph/graph/point_ops.h"

namespace fungraph::graph {

// What a merge test needs to know about a segment or a node. `grid` indexes `points` with a
// cell of at least the overlap radius.
struct MergeView {
  const Points* points = nullptr;
  const PointGrid* grid = nullptr;
  Eigen::AlignedBox3d bbox_m;
  std::span<const float> feature;
  std::string label;
};

struct ObjectMergeDecision {
  int candidate_idx = -1;  // -1: create a new node
  double geometric = 0;    // S of the chosen candidate
  double semantic = 0;
};

// S(u, v) of two views (0 when their boxes, grown by the radius, do not touch).
double ViewGeometricSimilarity(const MergeView& u, const MergeView& v, double radius_m);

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

// Majority label of a vote table (ties: the alphabetically first); empty for no votes.
std::string MajorityLabel(const std::map<std::string, int>& votes);

// Running mean f <- (f * n + x) / (n + 1) (paper eq. 2); an empty `f` with n == 0 becomes x.
// Features of another length than `f` are ignored (a mixed source; the vote still counts).
void UpdateRunningMean(std::vector<float>& f, int n, std::span<const float> x);

}  // namespace fungraph::graph
