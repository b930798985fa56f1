#pragma once
// Lifting (paper Sec. III-C, Detection): a detection's mask and the frame's depth become a 3D
// segment in the world frame, denoised with DBSCAN (largest cluster kept) and, for objects,
// voxel-downsampled.

#include <Eigen/Geometry>
#include <compare>
#include <functional>
#include <map>
#include <mutex>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/camera.h"
#include "fungraph/core/detection.h"
#include "fungraph/graph/options.h"
#include "fungraph/graph/point_ops.h"

namespace fungraph::graph {

// Which detection a segment comes from, stable across threads and runs: the frame's position in
// the build and the detection's index in that frame's detection list (before filtering). A node
// counts the distinct ids merged into it (theta_num), so a segment that joined several element
// nodes that merge later still counts once. -1 (unset): SceneGraphBuilder::AddFrame numbers the
// frame by its call order and the detection by the segment's index in the frame (set both parts
// in every frame, or neither).
struct DetectionId {
  int frame = -1;
  int detection = -1;
  friend auto operator<=>(const DetectionId&, const DetectionId&) = default;
};

// A lifted detection.
struct Segment {
  DetectionId detection_id;
  DetectionKind kind = DetectionKind::kObject;
  std::string label;                     // object class, or affordance name for elements
  std::optional<Affordance> affordance;  // elements
  double score = 0;
  std::vector<float> feature;
  Box2d box_px;
  Points points_m;      // world frame
  int parent_idx = -1;  // elements: index of the object segment of the same frame, or -1
  // Objects: every lifted (voxelised) point, before DBSCAN keeps the largest cluster. An object
  // seen as several pieces (a stove's cooktop and its knob strip) still touches the elements on
  // every piece; the builder uses it to choose element parents, then drops it.
  Points contact_points_m;
};

// Makes a CV_8UC1 mask of the image size for a detection that has none (the detect module's
// box-prompted depth segmenter in the builder). `depth_m` is the frame's depth.
using BoxSegmenter = std::function<cv::Mat(const Detection& detection, const cv::Mat& depth_m,
                                           int image_width, int image_height)>;

enum class LiftOutcome { kOk, kEmptyMask, kNoValidDepth, kTooFewPoints };
const char* LiftOutcomeName(LiftOutcome outcome);

struct LiftResult {
  LiftOutcome outcome = LiftOutcome::kOk;
  Segment segment;  // valid when outcome == kOk
};

// Back-projects the detection's mask (restricted to its box; the whole box when there is no mask
// and no segmenter) through `depth_m` (CV_32FC1 metres; may have another size than the rgb image:
// the mask is resized to it and the intrinsics scaled). Non-finite, non-positive or too far depth
// is skipped. `intrinsics` describe the rgb image the boxes and masks refer to.
LiftResult LiftDetection(const Detection& detection, const cv::Mat& depth_m,
                         const PinholeIntrinsics& intrinsics,
                         const Eigen::Isometry3d& world_from_cam, const LiftingOptions& options,
                         const BoxSegmenter& segmenter = {});

// Lift results kept across builds that read the same detections with the same lifting options
// and segmenter, keyed by frame id and the detection's index among the frame's detections. A
// sweep over post-detection thresholds (theta_bbox, merging, theta_num) then lifts each detection
// once: lifting a detection depends on nothing but the detection, the frame and those options.
// The owner keeps that invariant (one memo per detections x lifting options x segmenter).
// Thread-safe.
class LiftMemo {
 public:
  std::optional<LiftResult> Find(const std::string& frame_id, size_t detection_idx) const;
  void Put(const std::string& frame_id, size_t detection_idx, const LiftResult& result);
  size_t size() const;
  size_t hits() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, size_t>, LiftResult> results_;
  mutable size_t hits_ = 0;
};

}  // namespace fungraph::graph
