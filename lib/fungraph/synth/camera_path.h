#pragma once
// A smooth hand-held camera path: the operator walks an ellipse around the free floor area,
// looking outwards at the furniture, with slow sway in yaw, pitch, roll and height (sums of
// low-frequency sines whose phases come from the seed). Evaluated at any time, so hires (10 FPS)
// and lowres (60 FPS) frames lie on the same path.

#include <Eigen/Geometry>
#include <cstdint>

#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

class CameraPath {
 public:
  // `duration_s` is the length of the video; the path makes one full turn in that time.
  CameraPath(const SceneModel& model, uint64_t seed, int video_idx, double duration_s);
  // room_from_cam of an upright camera (x right, y down = gravity-ish, z forward) at time t_s.
  Eigen::Isometry3d RoomFromCam(double t_s) const;

 private:
  Eigen::Vector2d center_, radius_;
  double duration_s_ = 1, start_angle_ = 0, turn_sign_ = 1;
  double phase_[8] = {};
  double height_m_ = 1.4;
};

// Small smooth pose drift (COLMAP-like inaccuracy) at time t_s: rotation of up to `deg` degrees
// and translation of up to `metres`, applied as world_from_cam * drift.
Eigen::Isometry3d PoseDrift(uint64_t seed, int video_idx, double t_s, double deg, double metres);

}  // namespace fungraph::synth
