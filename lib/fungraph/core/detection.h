#pragma once
// 2D detections of one frame, whatever produced them (detections file, oracle, OpenCV DNN).
// The on-disk format is documented in docs/detections.md.

#include <optional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "fungraph/core/geometry.h"

namespace fungraph {

enum class DetectionKind { kObject, kElement };

struct Detection {
  DetectionKind kind = DetectionKind::kObject;
  std::string label;                      // object class ("cabinet") or affordance name
  std::optional<Affordance> affordance;   // set for elements
  double score = 0;                       // confidence in [0, 1]
  Box2d box_px;                           // in the frame's image (rgb) pixels
  cv::Mat mask;                           // CV_8UC1 full-frame mask (non-zero = inside), or empty
  std::vector<float> feature;             // e.g. a CLIP embedding, or empty
};

struct FrameDetections {
  std::string frame_id;  // FrameInfo::frame_id of the frame they belong to
  int image_width = 0, image_height = 0;
  std::vector<Detection> detections;
};

}  // namespace fungraph
