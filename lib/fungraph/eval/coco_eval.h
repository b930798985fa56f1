#pragma once
// 2D detection mAP exactly as pycocotools' COCOeval computes it for iouType "bbox": IoU
// thresholds 0.50:0.05:0.95, 101 recall points, area ranges all/small/medium/large
// (0-1e10, 0-32^2, 32^2-96^2, 96^2-1e10 px^2, on the GT's stored `area`), maxDets 1/10/100,
// crowd GT (iscrowd) matched by intersection over detection area and never counted as a miss,
// detections sorted by score with a stable sort (ties keep results-file order), precision with
// its envelope. Results are fractions in [0, 1]; -1 where pycocotools prints -1 (no GT).

#include <cstdint>
#include <string>
#include <vector>

#include "fungraph/io/coco.h"

namespace fungraph::eval {

struct CocoCategoryScores {
  int64_t id = 0;
  std::string name;
  double ap = -1;  // mAP50:95, area all, maxDets 100
  double ap50 = -1;
  size_t num_gt = 0;  // non-crowd GT
  size_t num_detections = 0;
};

struct CocoEvalResult {
  // The twelve numbers of COCOeval.summarize(), in its order.
  double map = -1, map50 = -1, map75 = -1, map_small = -1, map_medium = -1, map_large = -1;
  double ar1 = -1, ar10 = -1, ar100 = -1, ar_small = -1, ar_medium = -1, ar_large = -1;
  std::vector<CocoCategoryScores> categories;  // increasing id
  size_t num_images = 0, num_gt = 0, num_detections = 0;
  size_t num_detections_unknown_category = 0;  // not evaluated (pycocotools ignores them too)
};

// Throws kBadInput naming `results_source` when a detection names an image absent from the GT
// (pycocotools asserts), or has a non-finite score or box.
CocoEvalResult EvaluateCocoBoxes(const io::CocoDataset& gt, const std::vector<io::CocoResult>& dt,
                                 const std::string& results_source = "detections");

}  // namespace fungraph::eval
