#pragma once
// ARKitScenes camera files: .traj (one world-to-camera pose per line: ts rx ry rz tx ty tz,
// axis-angle radians and metres) and .pincam (one line: width height fx fy cx cy).

#include <Eigen/Geometry>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "fungraph/core/camera.h"

namespace fungraph::io {

struct TrajPose {
  std::string timestamp_text;  // first token exactly as written ("3081.960")
  double timestamp_s = 0;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
};

// Errors name the file, the line number and the offending text (wrong column count, non-finite).
std::vector<TrajPose> ReadTraj(std::istream& in, const std::string& source);
std::vector<TrajPose> ReadTraj(const std::filesystem::path& path);
// Timestamps written as given; rotation and translation with 9 significant decimals.
void WriteTraj(std::ostream& out, const std::vector<TrajPose>& poses);
void WriteTraj(const std::filesystem::path& path, const std::vector<TrajPose>& poses);

PinholeIntrinsics ReadPincam(std::istream& in, const std::string& source);
PinholeIntrinsics ReadPincam(const std::filesystem::path& path);
void WritePincam(std::ostream& out, const PinholeIntrinsics& k);
void WritePincam(const std::filesystem::path& path, const PinholeIntrinsics& k);

// "%.3f" of a timestamp, the spelling of SceneFun3D file names.
std::string FormatTimestamp(double timestamp_s);

}  // namespace fungraph::io
