#pragma once
// The job behind `fungraph-view` (docs/cli/view.md): reads a graph and, optionally, its scene
// (laser scan, annotations, camera trajectories, synthetic ground truth), task answers and an
// evaluation result, and writes one self-contained HTML page, atomically.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "fungraph/eval/scan_association.h"
#include "fungraph/view/view_model.h"

namespace fungraph::view {

struct ViewJob {
  std::filesystem::path graph_json;  // graph.json or its folder
  std::filesystem::path
      scene_dir;  // optional: ROOT/<visit_id> of a SceneFun3D (or synthetic) scene
  std::filesystem::path answers_json;  // optional: fungraph-query answers
  std::filesystem::path eval_json;     // optional: fungraph-eval links or seg result
  std::filesystem::path out_html;
  bool overwrite = false;
  ViewOptions options;
  eval::ScanAssociationOptions association;  // node points -> scan vertices, for outcomes
  double min_element_iou = 0.25;             // an element node matches an annotation at this IoU
};

// Returns a summary (file size, points shown of total, what was included). Throws kUsage for bad
// flags, kMissingInput / kBadInput naming the file, kOutput when the page cannot be written.
nlohmann::json RunViewJob(const ViewJob& job);

}  // namespace fungraph::view
