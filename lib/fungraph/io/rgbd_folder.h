#pragma once
// Posed RGB-D folders that are not SceneFun3D: the 7-Scenes layout
//   frame-XXXXXX.color.jpg|png, frame-XXXXXX.depth.png, frame-XXXXXX.pose.txt (camera-to-world
//   4x4, row-major), camera-intrinsics.txt (3x3 K; the image size comes from the first frame),
// and TUM RGB-D (rgb.txt, depth.txt, groundtruth.txt with tx ty tz qx qy qz qw, associated by
// nearest timestamp within max_time_diff_s).

#include <filesystem>
#include <memory>
#include <optional>

#include "fungraph/core/camera.h"
#include "fungraph/io/sequence.h"

namespace fungraph::io {

struct RgbdFolderOptions {
  double depth_metres_per_unit = 0.001;         // 7-Scenes and most Kinect data: millimetres
  bool orthonormalize_rotations = true;         // 7-Scenes rotation blocks are off by ~2e-4
  std::optional<PinholeIntrinsics> intrinsics;  // overrides camera-intrinsics.txt
  double tum_max_time_diff_s = 0.02;
  // 7-Scenes file names carry frame numbers, not times: timestamp_s = number / frame_rate_hz.
  double frame_rate_hz = 30.0;
};

// Detects the layout (7-Scenes or TUM) and opens it. Throws kMissingInput / kBadInput.
std::unique_ptr<Sequence> OpenRgbdFolder(const std::filesystem::path& dir,
                                         const RgbdFolderOptions& options = {});

}  // namespace fungraph::io
