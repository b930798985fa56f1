#include "fungraph/synth/camera_path.h"

#include <cmath>

#include "fungraph/core/random.h"

namespace fungraph::synth {

CameraPath::CameraPath(const SceneModel& model, uint64_t seed, int video_idx, double duration_s)
    : center_(model.walk_center_m), radius_(model.walk_radius_m), duration_s_(duration_s) {
  Rng rng(seed, 0xca11ull + static_cast<uint64_t>(video_idx));
  start_angle_ = rng.Uniform(0, 2 * M_PI);
  turn_sign_ = video_idx % 2 == 0 ? 1.0 : -1.0;
  for (double& p : phase_) p = rng.Uniform(0, 2 * M_PI);
  height_m_ = rng.Uniform(1.3, 1.5);
}

Eigen::Isometry3d CameraPath::RoomFromCam(double t_s) const {
  const double u = t_s / std::max(1e-6, duration_s_);  // 0..1 over the video
  const double angle = start_angle_ + turn_sign_ * 2 * M_PI * u;
  const double wob = 0.05 * std::sin(2 * M_PI * 3.1 * u + phase_[0]);
  const Eigen::Vector3d position(center_.x() + (radius_.x() + wob) * std::cos(angle),
                                 center_.y() + (radius_.y() + wob) * std::sin(angle),
                                 height_m_ + 0.06 * std::sin(2 * M_PI * 2.3 * u + phase_[1]));
  // Look outwards, swaying left/right and up/down like a person scanning the room.
  const double yaw = angle + 0.35 * std::sin(2 * M_PI * 4.0 * u + phase_[2]);
  const double pitch = -0.38 + 0.22 * std::sin(2 * M_PI * 5.0 * u + phase_[3]);
  const double roll = 0.04 * std::sin(2 * M_PI * 2.0 * u + phase_[4]);
  const Eigen::Vector3d forward(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                                std::sin(pitch));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = forward;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = position;
  return pose;
}

Eigen::Isometry3d PoseDrift(uint64_t seed, int video_idx, double t_s, double deg, double metres) {
  Rng rng(seed, 0xd41f7ull + static_cast<uint64_t>(video_idx));
  Eigen::Vector3d rot, trans;
  for (int i = 0; i < 3; ++i) {
    const double f1 = rng.Uniform(0.05, 0.2), p1 = rng.Uniform(0, 2 * M_PI);
    const double f2 = rng.Uniform(0.05, 0.2), p2 = rng.Uniform(0, 2 * M_PI);
    rot[i] = deg * M_PI / 180.0 * std::sin(2 * M_PI * f1 * t_s + p1);
    trans[i] = metres * std::sin(2 * M_PI * f2 * t_s + p2);
  }
  Eigen::Isometry3d drift = Eigen::Isometry3d::Identity();
  if (rot.norm() > 0)
    drift.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
  drift.translation() = trans;
  return drift;
}

}  // namespace fungraph::synth
