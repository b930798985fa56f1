#pragma once
// Plain data read from a scene: laser scan, annotations, task descriptions, motions, object boxes,
// and RGB-D frames. io reads and writes these; every algorithm works on them.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "fungraph/core/camera.h"
#include "fungraph/core/geometry.h"

namespace fungraph {

using Rgb8 = std::array<uint8_t, 3>;

// Points in file order (annotations index them). Colours are empty or one per point.
struct PointCloud {
  std::vector<Eigen::Vector3d> positions;  // m, in the cloud's frame (laser scan: Faro frame)
  std::vector<Rgb8> colors_rgb;

  size_t size() const { return positions.size(); }
  bool has_colors() const { return !colors_rgb.empty(); }
};

// One functional-element annotation over laser-scan vertices.
struct Annotation {
  std::string annot_id;
  std::vector<uint32_t> indices;    // scan vertex indices, file order of the scan
  std::optional<Affordance> label;  // absent in the 2024 pre-release variant
};

struct TaskDescription {
  std::string desc_id;
  std::vector<std::string> annot_ids;  // the elements this task needs
  std::string text;
};

struct Motion {
  std::string motion_id;
  std::string annot_id;
  std::string motion_type;         // "trans" or "rot"
  Eigen::Vector3d motion_dir{0, 0, 0};
  int64_t motion_origin_idx = -1;  // scan vertex index
  std::optional<std::string> motion_viz_orient;
};

// A scene's annotation files, with the JSON variant they were read from.
struct SceneAnnotations {
  std::string visit_id;
  std::vector<Annotation> annotations;
  bool prerelease_format = false;  // flat 2024 list without labels
};

// ARKitScenes 3dod object box, already in the frame the reader was asked for.
struct ObjectBox {
  std::string uid;    // may be empty
  std::string label;  // e.g. "cabinet"
  OrientedBox3d box;
};

// Sky direction of an ARKitScenes video (metadata.csv); hires frames of Left videos are portrait.
enum class SkyDirection { kUp, kDown, kLeft, kRight, kUnknown };

// Everything about one frame except its pixels.
struct FrameInfo {
  std::string frame_id;       // timestamp string as in the file name ("3081.960") or frame number
  double timestamp_s = 0;
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  std::string rgb_path, depth_path;
};

struct Frame {
  FrameInfo info;
  cv::Mat rgb;      // CV_8UC3, BGR (OpenCV order)
  cv::Mat depth_m;  // CV_32FC1 metres, 0 = invalid; may differ in size from rgb (then scaled)
};

// Frames a reader skipped and why, for the run report.
struct SkippedFrame {
  std::string frame_id;
  std::string path;
  std::string reason;  // "no pose", "no depth", "no intrinsics", "unreadable image"
};

}  // namespace fungraph
