#include "fungraph/bench/paper_results.h"

namespace fungraph::bench {

const std::vector<PaperTable1Row>& PaperTable1() {
  static const std::vector<PaperTable1Row> rows = {
      {"YOLO-Wv8.2", "-", 0.000, 0.000}, {"GroundingDINO", "-", 0.000, 0.007},
      {"YOLOv11", "T", 0.075, 0.224},    {"RT-DETR", "T", 0.086, 0.267},
      {"YOLOv11", "ST", 0.136, 0.150},   {"RT-DETR", "ST", 0.210, 0.262}};
  return rows;
}

const std::vector<PaperApRow>& PaperTable2() {
  static const std::vector<PaperApRow> rows = {
      {"Foot Push", 0.000, 0.000, 0.200, 0.467}, {"Tip Push", 0.100, 0.199, 0.284, 0.284},
      {"Rotate", 0.061, 0.199, 0.256, 0.286},    {"Pinch Pull", 0.017, 0.066, 0.248, 0.315},
      {"Hook Pull", 0.000, 0.000, 0.101, 0.101}, {"Hook Turn", 0.095, 0.252, 0.377, 0.590},
      {"Key Press", 0.141, 0.404, 0.658, 0.658}, {"Average", 0.059, 0.160, 0.303, 0.386},
      {"Mask3D-F", 0.079, 0.183, 0.266, nullptr}};
  return rows;
}

const std::vector<PaperTable3Row>& PaperTable3() {
  static const std::vector<PaperTable3Row> rows = {{0.2, 0.044, 0.088, 0.242, 0.323},
                                                   {0.3, 0.051, 0.104, 0.276, 0.340},
                                                   {0.4, 0.059, 0.160, 0.303, 0.386},
                                                   {0.5, 0.050, 0.108, 0.276, 0.372},
                                                   {0.6, 0.036, 0.080, 0.221, 0.349}};
  return rows;
}

const std::vector<PaperTable4Row>& PaperTable4() {
  static const std::vector<PaperTable4Row> rows = {
      {"423070", 8, 0.0, 0.250, 0.500, 0.500},  {"423306", 3, 0.0, 0.000, 0.333, 0.667},
      {"423738", 21, 0.0, 0.571, 0.333, 0.857}, {"434892", 5, 0.0, 0.400, 0.400, 0.400},
      {"435357", 10, 0.0, 0.500, 0.300, 0.600}, {"435715", 12, 0.0, 0.083, 0.333, 0.750},
      {"435724", 10, 0.0, 0.100, 0.100, 0.200}, {"442392", 8, 0.0, 0.250, 0.375, 0.375},
      {"464754", 18, 0.0, 0.222, 0.278, 0.444}, {"467330", 4, 0.0, 0.500, 1.000, 1.000},
      {"Total", 99, 0.0, 0.313, 0.333, 0.586}};
  return rows;
}

std::vector<std::string> PaperAffordanceOrder(bool paper7) {
  std::vector<std::string> order = {"foot_push", "tip_push",  "rotate",   "pinch_pull",
                                    "hook_pull", "hook_turn", "key_press"};
  if (!paper7) {
    order.push_back("plug_in");
    order.push_back("unplug");
  }
  return order;
}

}  // namespace fungraph::bench
