#pragma once
// Oracle detector: detections derived from ground truth, with a seeded noise model. It answers the
// paper's question in IV-B (what does the 2D -> 3D lifting lose?) without a detector, and lets CI
// run noise sweeps.
//
// Ground truth per frame (GroundTruthInstance):
//   elements - the scene's functional-element annotations (laser-scan vertex indices) projected
//              into the frame exactly as fungraph-dataset does (dataset::ProjectAnnotations with
//              the "projection" thresholds: depth agreement, box area, visible fraction);
//   objects  - synthetic scenes: the objects' scan indices, with those of their elements (parts
//              belong to the object's box and mask), projected the same way (with the object
//              thresholds below, since large objects are rarely seen whole); real scenes:
//              the video's 3dod boxes (8 projected corners give the box, depth pixels that
//              back-project inside the 3D box give the mask).
//   masks    - the synthetic instance-id image when the scene has one (exact), else the visible
//              pixels densified by a morphological closing sized to the scan's point spacing.
// Noise (all off by default), drawn from Rng(seed, frame_idx) with one sub-stream per ground-truth
// instance, so one instance's noise does not change when another is missed:
//   miss_rate, label_confusion (another label of the same kind from the scene's vocabulary),
//   box_jitter (each edge moves by N(0, ratio * box size)), mask dilation / erosion
//   (mask_dilate_px + round(N(0, mask_morph_sigma_px)) px; masks are clipped to the noisy box as a
//   box-prompted segmenter would), score ~ U(score_min, score_max), false positives (a Poisson-like
//   count of random boxes with elliptical masks and random labels, scores ~ U(fp_score_min,
//   fp_score_max)), features = the true label's unit embedding + N(0, feature_noise^2 / dim) per
//   component, renormalised (so the expected cosine to the clean embedding is about
//   1 / sqrt(1 + feature_noise^2), and distinct labels are near-orthogonal).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/detection.h"
#include "fungraph/core/options.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/dataset/projection.h"
#include "fungraph/detect/oracle_blocks.h"
#include "fungraph/detect/source.h"

namespace fungraph::detect {

struct OracleOptions {
  uint64_t seed = 0;
  bool objects = true;   // emit object detections
  bool elements = true;  // emit element detections
  bool masks = true;     // false: box-only detections (the builder then segments from depth)
  int feature_dim = 64;  // 0: no features (semantic similarity falls back to labels)
  // Objects: share of their scan vertices visible. The scan samples every face, also those against
  // walls and neighbours no camera sees, so a built-in oven or drawer unit never shows much more
  // than its front (about 20 %); 0.05 detects them whenever their front is in view.
  double object_min_visible_fraction = 0.05;
  double object_min_mask_px = 800;  // objects need this many mask pixels
  double point_spacing_m = 0.005;   // scan point spacing (SceneFun3D: 5 mm); see DensifiedMask
  // Noise model.
  double miss_rate = 0;
  double label_confusion = 0;
  double box_jitter = 0;   // sigma of each edge as a fraction of the box's width / height
  int mask_dilate_px = 0;  // > 0 dilates, < 0 erodes every mask
  double mask_morph_sigma_px = 0;
  double score_min = 1, score_max = 1;
  double false_positives_per_frame = 0;
  double fp_score_min = 0.4, fp_score_max = 0.9;
  double fp_min_size_ratio = 0.02, fp_max_size_ratio = 0.3;  // of the image width / height
  double feature_noise = 0;

  static const OptionTable<OracleOptions>& Table();  // group "oracle"
};

struct GroundTruthInstance {
  DetectionKind kind = DetectionKind::kObject;
  std::string label;
  std::optional<Affordance> affordance;
  Box2d box_px;
  cv::Mat mask;  // CV_8UC1 image size, non-empty
  // The bounding rectangle of the nonzero pixels of `mask` (empty: not known), so the noise
  // model clears and counts only where it must.
  cv::Rect mask_bounds;
};

// Everything the oracle needs about a scene, read once (detect/oracle_io.cpp).
struct OracleGroundTruth {
  std::string source;  // for messages: the visit folder
  std::vector<Eigen::Vector3d> scan_points_world;
  SceneAnnotations annotations;  // elements
  struct ScanObject {
    std::string label;
    // The object's vertices and those of its functional elements: a detector's box and mask of
    // a sink include its tap, a fridge's its handles (parts stick out of the bare body).
    std::vector<uint32_t> scan_indices;
    uint16_t instance_id = 0;                 // in the synthetic instance images (0: none)
    std::vector<uint16_t> part_instance_ids;  // its elements' instance ids
  };
  std::vector<ScanObject> scan_objects;  // synthetic ground truth
  std::vector<ObjectBox> box_objects;    // 3dod boxes (real scenes), laser frame
  // Annotation index -> synthetic instance id (0: none), same length as annotations.
  std::vector<uint16_t> element_instance_ids;
  // Synthetic instance-id images: <visit>/synthetic_gt/<video>/instances/ (empty: none).
  std::filesystem::path visit_dir;
  std::string video_id;
  bool has_instance_images = false;
};

// Reads the scan, annotations and objects: synthetic ground truth when the visit has one, else
// the video's 3dod boxes when present, else no objects.
OracleGroundTruth LoadOracleGroundTruth(const std::filesystem::path& visit_dir,
                                        const std::string& video_id);
// The synthetic instance-id image of a frame (CV_16UC1), or an empty Mat when absent.
cv::Mat ReadInstanceImage(const std::filesystem::path& path);

// The scene's point sets in blocks (oracle_blocks.h): its scan objects', then its annotations'.
// Built once per scene; GroundTruthInFrame projects only the blocks a frame can see.
PointSetBlocks OracleBlocks(const OracleGroundTruth& gt);

// Noise-free ground truth of one frame. `instance_ids` is the frame's instance-id image or empty.
// `blocks` is OracleBlocks(gt); the overload without it builds them (for a single frame).
std::vector<GroundTruthInstance> GroundTruthInFrame(const OracleGroundTruth& gt,
                                                    const PointSetBlocks& blocks,
                                                    const FrameInfo& info, const cv::Mat& depth_m,
                                                    const cv::Mat& instance_ids,
                                                    const dataset::ProjectionOptions& projection,
                                                    const OracleOptions& options);
std::vector<GroundTruthInstance> GroundTruthInFrame(const OracleGroundTruth& gt,
                                                    const FrameInfo& info, const cv::Mat& depth_m,
                                                    const cv::Mat& instance_ids,
                                                    const dataset::ProjectionOptions& projection,
                                                    const OracleOptions& options);

// Deterministic unit vector of `dim` floats for a label (the same on every platform).
std::vector<float> LabelEmbedding(const std::string& label, int dim);

// Applies the noise model to one frame's ground truth (pure; depends on frame_idx, not on order
// of calls). A moved-in `truth` lends its masks to the detections instead of being copied.
// `object_labels` / `element_labels` are the vocabularies for confusion and false positives.
FrameDetections ApplyOracleNoise(std::vector<GroundTruthInstance> truth,
                                 const std::string& frame_id, int width, int height,
                                 size_t frame_idx, const OracleOptions& options,
                                 const std::vector<std::string>& object_labels,
                                 const std::vector<std::string>& element_labels);

class OracleDetector : public DetectionSource {
 public:
  OracleDetector(OracleGroundTruth gt, OracleOptions options,
                 dataset::ProjectionOptions projection);
  std::string name() const override { return "oracle"; }
  // Needs frame.depth_m (the occlusion test); frame.rgb is not read.
  FrameDetections Detect(const Frame& frame, size_t frame_idx) const override;
  bool NeedsColor() const override { return false; }
  const OracleOptions& options() const { return options_; }
  const dataset::ProjectionOptions& projection() const { return projection_; }

 private:
  OracleGroundTruth gt_;
  PointSetBlocks blocks_;  // OracleBlocks(gt_)
  OracleOptions options_;
  dataset::ProjectionOptions projection_;
  std::vector<std::string> object_labels_, element_labels_;
};

}  // namespace fungraph::detect
