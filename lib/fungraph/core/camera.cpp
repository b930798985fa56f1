#include "fungraph/core/camera.h"

#include <Eigen/SVD>
#include <cmath>

#include "fungraph/core/error.h"

namespace fungraph {

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

PinholeIntrinsics PinholeIntrinsics::Scaled(double scale) const {
  PinholeIntrinsics out = *this;
  out.width = static_cast<int>(std::lround(width * scale));
  out.height = static_cast<int>(std::lround(height * scale));
  out.fx *= scale;
  out.fy *= scale;
  // Pixel centres at integers: the continuous edge -0.5 maps to -0.5.
  out.cx = (cx + 0.5) * scale - 0.5;
  out.cy = (cy + 0.5) * scale - 0.5;
  return out;
}

void ValidateIntrinsics(const PinholeIntrinsics& k, const std::string& source) {
  if (k.width <= 0 || k.height <= 0)
    ThrowBadInput(source, "image size must be positive",
                  std::to_string(k.width) + "x" + std::to_string(k.height));
  for (double f : {k.fx, k.fy})
    if (!std::isfinite(f) || f <= 0) ThrowBadInput(source, "focal length must be finite and > 0",
                                                   std::to_string(f));
  for (double c : {k.cx, k.cy})
    if (!std::isfinite(c)) ThrowBadInput(source, "principal point must be finite", std::to_string(c));
}

std::vector<Eigen::Vector3d> DepthToWorldPoints(const cv::Mat& depth_m,
                                                const PinholeIntrinsics& intrinsics,
                                                const Eigen::Isometry3d& world_from_cam,
                                                const cv::Mat& mask, int stride,
                                                std::vector<Eigen::Vector2i>* pixels_out) {
  CV_Assert(depth_m.type() == CV_32FC1);
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == depth_m.size()));
  CV_Assert(stride >= 1);
  std::vector<Eigen::Vector3d> points;
  if (pixels_out) pixels_out->clear();
  for (int row = 0; row < depth_m.rows; row += stride) {
    const float* depth_row = depth_m.ptr<float>(row);
    const uint8_t* mask_row = mask.empty() ? nullptr : mask.ptr<uint8_t>(row);
    for (int col = 0; col < depth_m.cols; col += stride) {
      const float d = depth_row[col];
      if (!(d > 0.f) || !std::isfinite(d)) continue;
      if (mask_row && mask_row[col] == 0) continue;
      points.push_back(world_from_cam * BackProject(intrinsics, col, row, d));
      if (pixels_out) pixels_out->emplace_back(col, row);
    }
  }
  return points;
}

Eigen::Matrix3d RotationFromAxisAngle(const Eigen::Vector3d& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-12) {
    // First-order expansion; exact to double precision at this size.
    Eigen::Matrix3d skew;
    skew << 0, -axis_angle.z(), axis_angle.y(), axis_angle.z(), 0, -axis_angle.x(),
        -axis_angle.y(), axis_angle.x(), 0;
    return Eigen::Matrix3d::Identity() + skew;
  }
  return Eigen::AngleAxisd(angle, axis_angle / angle).toRotationMatrix();
}

Eigen::Vector3d AxisAngleFromRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.axis() * aa.angle();
}

Eigen::Isometry3d IsometryFromAxisAngle(const Eigen::Vector3d& axis_angle,
                                        const Eigen::Vector3d& translation) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = RotationFromAxisAngle(axis_angle);
  t.translation() = translation;
  return t;
}

Eigen::Matrix3d Orthonormalized(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) *= -1;
    r = u * svd.matrixV().transpose();
  }
  return r;
}

}  // namespace fungraph
