#pragma once
// What a fungraph-view page shows, as plain data: the graph (nodes, boxes, edges, points coloured
// by node), the laser scan subsampled to a point budget, task answers, per-element evaluation
// outcomes and camera trajectories. BuildViewDocument turns them into the page's JSON meta block
// and binary point blocks (docs/cli/view.md). No file access here: view_job.h reads the inputs.
#include <Eigen/Geometry>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/scene_graph.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/eval/scan_association.h"
#include "fungraph/query/grounding.h"
#include "fungraph/view/encoding.h"

namespace fungraph::view {

inline constexpr const char* kViewFormat = "fungraph-view";
inline constexpr int kViewFormatVersion = 1;
inline constexpr const char* kStatusTruePositive = "tp";
inline constexpr const char* kStatusFalsePositive = "fp";

// Per-element outcome of an evaluation: element node id -> "tp" | "fp", and the ground-truth
// elements no node found (with their box when the scan is known).
struct EvalOutcome {
  std::string source;  // what it was computed from, shown in the page
  std::map<std::string, std::string> status;
  struct Missed {
    std::string annot_id;
    std::string name;
    std::optional<Eigen::AlignedBox3d> bbox_m;  // world frame
  };
  std::vector<Missed> missed;
};

struct Trajectory {
  std::string video_id;
  std::vector<Eigen::Vector3d> positions_m;  // camera centres, world frame, time order
};

struct ViewInputs {
  const SceneGraph* graph = nullptr;
  const PointCloud* scan = nullptr;  // optional
  std::optional<query::GroundingResult> answers;
  std::optional<EvalOutcome> eval;
  std::vector<Trajectory> trajectories;
};

struct ViewOptions {
  size_t points_budget = 400000;  // graph + scan points in the file
  double scan_dim = 0.4;          // scan colours are multiplied by this (drawn behind the graph)
  int point_size_px = 3;          // graph points
  int scan_point_size_px = 1;
  size_t max_trajectory_points = 2000;  // per video, evenly subsampled
};

struct ViewDocument {
  nlohmann::json meta;
  std::vector<std::pair<std::string, PointBlock>> blocks;  // block id -> block
};

// How many graph and scan points the budget keeps: the graph's points first (at most half the
// budget when there is a scan, since the graph is what the page is about), the scan the rest.
struct PointSplit {
  size_t graph = 0, scan = 0;
};
PointSplit SplitPointBudget(size_t graph_points, size_t scan_points, size_t budget);

// The colour of node `node_idx` (sRGB): evenly spaced hues (golden-ratio steps), objects paler
// than elements, none of them the answer highlight (yellow) or the dimmed grey.
Rgb8 NodeColor(size_t node_idx, NodeKind kind);

// Throws kBadInput naming `answers_source` when the answers name a node the graph lacks.
ViewDocument BuildViewDocument(const ViewInputs& inputs, const ViewOptions& options,
                               const std::string& answers_source = "answers");

// Outcomes from a `fungraph-eval links` result (rows per ground-truth element with the matched
// element node): matched rows are true positives, rows without a node are missed, element nodes
// no row names are false positives. Throws kBadInput naming `source` for another shape, or rows of
// another scene than the graph's.
EvalOutcome EvalFromLinksJson(const nlohmann::json& links, const SceneGraph& graph,
                              const std::string& source);

// Outcomes against a scene's annotations (real or synthetic): element nodes with an affordance,
// most confident first, each take the unmatched annotation of the same affordance with the
// highest IoU >= min_iou over scan vertices (node points associated to the scan as for Task 1).
// `names` maps annot_id to a readable name (synthetic ground truth), may be empty.
EvalOutcome EvalFromAnnotations(const SceneGraph& graph, const PointCloud& scan,
                                const SceneAnnotations& annotations,
                                const eval::ScanAssociationOptions& association, double min_iou,
                                const std::map<std::string, std::string>& names,
                                const std::string& source);

}  // namespace fungraph::view
