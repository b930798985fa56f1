#pragma once
// Association of predicted 3D points to laser-scan vertices (FunGraph paper Sec. IV: each
// predicted point takes its 8 nearest scan points within 5 mm). The index is an exact uniform
// grid over the scan with cells of the search radius: a fixed-radius k-nearest query visits the
// 3x3x3 block around the query, so it is exact, needs no tuning and no Open3D in headers.
// Ties in distance are broken by vertex index, so results never depend on threads.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "fungraph/core/options.h"
#include "fungraph/core/scene_graph.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {

struct ScanAssociationOptions {
  int neighbours = 8;             // nearest scan vertices each predicted point takes
  double max_distance_m = 0.005;  // only scan vertices within this distance (m)
  static const OptionTable<ScanAssociationOptions>& Table();  // group "scan_association"
};

class ScanIndex {
 public:
  // `cell_size_m` should be the search radius (queries with a larger radius still work, slower).
  // Positions are kept in double relative to the scan's minimum corner.
  ScanIndex(const std::vector<Eigen::Vector3d>& scan_positions_m, double cell_size_m);

  size_t size() const { return num_points_; }
  // Up to `k` scan vertex indices within `radius_m` of `query_m`, nearest first (ties by index).
  void Nearest(const Eigen::Vector3d& query_m, int k, double radius_m,
               std::vector<uint32_t>& out) const;

 private:
  uint64_t KeyOf(int64_t cx, int64_t cy, int64_t cz) const;
  bool CellOf(const Eigen::Vector3d& p, int64_t& cx, int64_t& cy, int64_t& cz) const;

  size_t num_points_ = 0;
  double cell_m_ = 0;
  Eigen::Vector3d origin_m_ = Eigen::Vector3d::Zero();
  int64_t dims_[3] = {0, 0, 0};
  std::vector<uint64_t> cell_keys_;     // sorted unique keys of non-empty cells
  std::vector<uint32_t> cell_begin_;    // offsets into sorted_*; size cell_keys_.size() + 1
  std::vector<uint32_t> sorted_index_;  // scan vertex index, grouped by cell
  std::vector<Eigen::Vector3d> sorted_position_;  // relative to origin_m_
};

// The union of the associated scan vertices of `points_m`, sorted and unique. Parallel over
// points; deterministic.
std::vector<uint32_t> AssociatePoints(const ScanIndex& index,
                                      const std::vector<Eigen::Vector3d>& points_m,
                                      const ScanAssociationOptions& options);

// A prediction as 3D points (laser/world frame), before association.
struct PointPrediction {
  int class_id = 1;  // affordance class id 1..9
  double confidence = 0;
  std::vector<Eigen::Vector3d> points_m;
  std::string source;  // e.g. "<graph.json> node F3"
};

// Element nodes that carry an affordance (not exclude), in node order: class = affordance id,
// confidence = node confidence, points = node points. `source` names the graph in messages.
std::vector<PointPrediction> PredictionsFromSceneGraph(const SceneGraph& graph,
                                                       const std::string& source);

// Associates every prediction to the scan (parallel over predictions and points). A prediction
// whose points reach no scan vertex becomes an empty mask (the scorer drops it, as the official
// script drops empty masks).
std::vector<PredictionMask> AssociatePredictions(const ScanIndex& index,
                                                 const std::vector<PointPrediction>& predictions,
                                                 const ScanAssociationOptions& options);

}  // namespace fungraph::eval
