#pragma once
// A smooth hand-held camera path through the room, like a SceneFun3D capture: the operator walks
// from one group of functional elements to the next (handles of one cabinet, the knobs of the
// stove, the switch by the door), stops in front of each group at arm's length to a couple of
// metres and films it, then turns to the next. Viewpoints are chosen free of furniture with a clear
// line of sight to the group (ray test against the scene's triangles); groups are visited in
// order around the room. Slow sway in position and gaze (low-frequency sines, phases from the
// seed) makes it hand-held. A scene without elements gets a walk around the free floor ellipse,
// looking outwards. Evaluated at any time, so hires (10 FPS) and lowres (60 FPS) frames lie on the
// same path.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

class CameraPath {
 public:
  // `duration_s` is the length of the video: the tour (or the ellipse) takes exactly that long.
  // Odd videos visit the groups in the opposite order, from another start.
  CameraPath(const SceneModel& model, uint64_t seed, int video_idx, double duration_s);
  // room_from_cam of an upright camera (x right, y down = gravity-ish, z forward) at time t_s.
  Eigen::Isometry3d RoomFromCam(double t_s) const;

 private:
  struct Stop {
    Eigen::Vector3d eye_m;     // camera position, room frame
    Eigen::Vector3d target_m;  // what it looks at
  };
  Eigen::Isometry3d EllipsePose(double u) const;

  std::vector<Stop> stops_;  // empty: the ellipse walk
  Eigen::Vector2d center_, radius_;
  double duration_s_ = 1, start_angle_ = 0, turn_sign_ = 1;
  double phase_[8] = {};
  double height_m_ = 1.4;
};

// Small smooth pose drift (COLMAP-like inaccuracy) at time t_s: rotation of up to `deg` degrees
// and translation of up to `metres`, applied as world_from_cam * drift.
Eigen::Isometry3d PoseDrift(uint64_t seed, int video_idx, double t_s, double deg, double metres);

}  // namespace fungraph::synth
