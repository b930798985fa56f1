#pragma once
// The FunGraph paper's published numbers (Rotondi et al., IROS 2025, ../shared/paper/, Tables
// I-IV), transcribed as fractions (the paper prints percentages), to stand beside ours in the
// tables of a suite with "paper_reference": true. A dash in the paper is null.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fungraph::bench {

struct PaperTable1Row {
  std::string model, dataset;
  double map, map50;
};
struct PaperApRow {
  std::string label;  // affordance, "Average" or "Mask3D-F [delitzas2024scenefun3d]"
  nlohmann::json ap, ap50, ap25, ap10;
};
struct PaperTable3Row {
  double confidence, ap, ap50, ap25, ap10;
};
struct PaperTable4Row {
  std::string scene;
  int queries;
  double cg_ap25, cg_ap_gt0, fg_ap25, fg_ap_gt0;
};

const std::vector<PaperTable1Row>& PaperTable1();
const std::vector<PaperApRow>& PaperTable2();
const std::vector<PaperTable3Row>& PaperTable3();
const std::vector<PaperTable4Row>& PaperTable4();

// Affordance names in the row order of the paper's Table II; with `paper7` false, plug_in and
// unplug follow.
std::vector<std::string> PaperAffordanceOrder(bool paper7);

}  // namespace fungraph::bench
