#pragma once
// Ground truth that only synthetic scenes have (real SceneFun3D data lacks it), kept in a separate
// folder that no reader of real data needs: <visit_dir>/synthetic_gt/ground_truth.json and,
// optionally, per-frame instance-id images of the hires frames at
// SyntheticInstancePath(visit_dir, video_id, ts) =
// <visit_dir>/synthetic_gt/<video_id>/instances/<video_id>_<ts>.png (uint16; 0 = background,
// 1 + i for objects[i], 1 + objects.size() + j for elements[j]). Written by fungraph-synth;
// format in docs/synthetic.md.

#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "fungraph/core/geometry.h"
#include "fungraph/core/scene_types.h"

namespace fungraph::io {

struct SyntheticObject {
  std::string object_id;               // e.g. "fridge_0"
  std::string label;                   // ARKitScenes-style class: "refrigerator", "cabinet", ...
  OrientedBox3d box;                   // laser-scan frame
  std::vector<uint32_t> scan_indices;  // laser-scan vertices sampled on this object
};

struct SyntheticElement {
  std::string annot_id;          // matches <visit>_annotations.json
  std::string parent_object_id;  // SyntheticObject::object_id, or empty (e.g. a wall switch
                                 // whose parent is the wall object "wall_2" is NOT empty)
  Affordance label = Affordance::kRotate;
  std::string name;  // contextual name, e.g. "freezer handle", "oven knob"
};

struct SyntheticVideo {
  std::string video_id;
  SkyDirection sky_direction = SkyDirection::kUp;  // Left: hires frames are portrait
  size_t hires_frames = 0;
  size_t lowres_frames = 0;
};

struct SyntheticGroundTruth {
  std::string visit_id;
  std::string preset;
  uint64_t seed = 0;
  std::vector<SyntheticObject> objects;
  std::vector<SyntheticElement> elements;
  std::vector<SyntheticVideo> videos;
  // The generator's room frame (floor at z = 0, z up) in the laser frame.
  Eigen::Isometry3d laser_from_room = Eigen::Isometry3d::Identity();
};

std::filesystem::path SyntheticGroundTruthPath(const std::filesystem::path& visit_dir);
bool HasSyntheticGroundTruth(const std::filesystem::path& visit_dir);
SyntheticGroundTruth ReadSyntheticGroundTruth(const std::filesystem::path& visit_dir);
void WriteSyntheticGroundTruth(const std::filesystem::path& visit_dir,
                               const SyntheticGroundTruth& gt);
std::filesystem::path SyntheticInstancePath(const std::filesystem::path& visit_dir,
                                            const std::string& video_id,
                                            const std::string& timestamp_text);
// Instance-id image of a frame, CV_16UC1, or an empty Mat when the file does not exist.
cv::Mat ReadSyntheticInstanceImage(const std::filesystem::path& visit_dir,
                                   const std::string& video_id, const std::string& timestamp_text);
// Writes a CV_16UC1 instance image as a 16-bit PNG, atomically (creates the folder).
void WriteSyntheticInstanceImage(const std::filesystem::path& visit_dir,
                                 const std::string& video_id, const std::string& timestamp_text,
                                 const cv::Mat& instance_ids);

}  // namespace fungraph::io
