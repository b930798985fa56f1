#pragma once
// Pinhole camera model. Camera axes: x right, y down, z forward (OpenCV / ARKit after SceneFun3D's
// conversion). Pixel centres sit at integer coordinates: pixel (col, row) covers
// [col - 0.5, col + 0.5) x [row - 0.5, row + 0.5), so a projected point lands in pixel
// (round(u), round(v)). Positions are double: laser scans sit ~90 m from the origin.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fungraph {

struct PinholeIntrinsics {
  int width = 0;   // px
  int height = 0;  // px
  double fx = 0, fy = 0;  // focal lengths, px
  double cx = 0, cy = 0;  // principal point, px

  Eigen::Matrix3d K() const;
  // Same camera for an image scaled by `scale` in both directions.
  PinholeIntrinsics Scaled(double scale) const;
  bool operator==(const PinholeIntrinsics&) const = default;
};

// Throws a kBadInput Error naming `source` if sizes are not positive or focal lengths are not
// finite and positive.
void ValidateIntrinsics(const PinholeIntrinsics& intrinsics, const std::string& source);

// Continuous pixel coordinates (u, v) of a point in the camera frame; z must be > 0.
inline Eigen::Vector2d ProjectToPixel(const PinholeIntrinsics& k, const Eigen::Vector3d& p_in_cam) {
  return {k.fx * p_in_cam.x() / p_in_cam.z() + k.cx, k.fy * p_in_cam.y() / p_in_cam.z() + k.cy};
}

// Pixel index containing continuous coordinate `u` (see the convention above).
inline int PixelIndex(double u) { return static_cast<int>(std::floor(u + 0.5)); }

inline bool InsideImage(const PinholeIntrinsics& k, int col, int row) {
  return col >= 0 && row >= 0 && col < k.width && row < k.height;
}

// Point in the camera frame seen at pixel coordinates (u, v) with depth z = depth_m.
inline Eigen::Vector3d BackProject(const PinholeIntrinsics& k, double u, double v, double depth_m) {
  return {(u - k.cx) * depth_m / k.fx, (v - k.cy) * depth_m / k.fy, depth_m};
}

// Back-projects every valid pixel (finite, > 0) of a CV_32FC1 depth image (metres) into the world
// frame, visiting rows then columns with the given stride. When `mask` (CV_8UC1, same size) is
// given only its non-zero pixels are used. `pixels_out`, if given, receives (col, row) per point.
std::vector<Eigen::Vector3d> DepthToWorldPoints(const cv::Mat& depth_m,
                                                const PinholeIntrinsics& intrinsics,
                                                const Eigen::Isometry3d& world_from_cam,
                                                const cv::Mat& mask = cv::Mat(), int stride = 1,
                                                std::vector<Eigen::Vector2i>* pixels_out = nullptr);

// Axis-angle vector (axis * angle, radians) <-> rotation matrix. Small angles are handled exactly.
Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle);
Eigen::Vector3d AxisAngleFromRotation(const Eigen::Matrix3d& rotation);

// Rigid transform from an axis-angle rotation and a translation (`p_out = R p_in + t`).
Eigen::Isometry3d IsometryFromAxisAngle(const Eigen::Vector3d& axis_angle,
                                        const Eigen::Vector3d& translation);

// Nearest rotation to `m` (SVD), for poses whose rotation blocks are slightly off (7-Scenes).
Eigen::Matrix3d Orthonormalized(const Eigen::Matrix3d& m);

}  // namespace fungraph
