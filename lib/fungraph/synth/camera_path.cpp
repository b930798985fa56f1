#include "fungraph/synth/camera_path.h"

#include <algorithm>
#include <cmath>

#include "fungraph/core/random.h"

namespace fungraph::synth {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kGroupRadiusM = 0.6;       // elements this close to a group's first join it
constexpr double kWallMarginM = 0.25;       // eyes stay this far from the walls
constexpr double kFurnitureMarginM = 0.15;  // ... and from object boxes
constexpr double kDwellShare = 0.55;        // share of a stop's time spent at it (rest: moving on)

// Möller-Trumbore: does the segment a -> a + ab cross the triangle?
bool SegmentHitsTriangle(const Vector3d& a, const Vector3d& ab, const Triangle& t) {
  const Vector3d e1 = t.b - t.a, e2 = t.c - t.a;
  const Vector3d p = ab.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-12) return false;
  const double inv = 1.0 / det;
  const Vector3d s = a - t.a;
  const double u = s.dot(p) * inv;
  if (u < 0 || u > 1) return false;
  const Vector3d q = s.cross(e1);
  const double v = ab.dot(q) * inv;
  if (v < 0 || u + v > 1) return false;
  const double hit = e2.dot(q) * inv;
  return hit > 0 && hit < 1;
}

struct Group {
  Vector3d target = Vector3d::Zero();
  Vector2d facing = Vector2d::Zero();  // horizontal outward direction, unit
  std::vector<int> elements;
};

// Elements grouped by proximity, in order of their angle around the walk centre.
std::vector<Group> GroupElements(const SceneModel& model) {
  std::vector<int> order(model.elements.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  const auto angle = [&](int i) {
    const Vector3d& c = model.elements[static_cast<size_t>(i)].center_room;
    return std::atan2(c.y() - model.walk_center_m.y(), c.x() - model.walk_center_m.x());
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return angle(a) < angle(b); });
  std::vector<Group> groups;
  for (int i : order) {
    const ElementSpec& e = model.elements[static_cast<size_t>(i)];
    if (groups.empty() ||
        (model.elements[static_cast<size_t>(groups.back().elements.front())].center_room -
         e.center_room)
                .norm() > kGroupRadiusM)
      groups.emplace_back();
    groups.back().elements.push_back(i);
  }
  for (Group& g : groups) {
    Vector2d facing = Vector2d::Zero();
    for (int i : g.elements) {
      const ElementSpec& e = model.elements[static_cast<size_t>(i)];
      g.target += e.center_room / static_cast<double>(g.elements.size());
      facing += e.facing_room.head<2>();
    }
    // Elements facing up (a keyboard, a cooktop) are filmed from the room's middle.
    if (facing.norm() < 0.3 * static_cast<double>(g.elements.size()))
      facing = model.walk_center_m - g.target.head<2>();
    g.facing = facing.norm() > 1e-9 ? facing.normalized() : Vector2d(1, 0);
  }
  return groups;
}

// Number of the group's elements the eye sees (clear segment to their centres), or -1 when the
// eye is not in free space (near a wall, inside furniture).
int VisibleElements(const SceneModel& model, const Group& g, const Vector3d& eye) {
  const Vector3d& room = model.room_size_m;
  if (eye.x() < kWallMarginM || eye.y() < kWallMarginM || eye.x() > room.x() - kWallMarginM ||
      eye.y() > room.y() - kWallMarginM || eye.z() > room.z() - kWallMarginM)
    return -1;
  for (const ObjectSpec& o : model.objects)
    if (o.label != "wall" && o.label != "floor" && o.label != "ceiling" &&
        o.box_room.Contains(eye, kFurnitureMarginM))
      return -1;
  int visible = 0;
  for (int e : g.elements) {
    // Stop short of the centre: the element sits on (or just in front of) its parent's surface.
    const Vector3d ab = 0.97 * (model.elements[static_cast<size_t>(e)].center_room - eye);
    bool blocked = false;
    for (const Triangle& t : model.triangles) {
      if (t.owner.is_element && static_cast<int>(t.owner.idx) == e) continue;
      if (SegmentHitsTriangle(eye, ab, t)) {
        blocked = true;
        break;
      }
    }
    visible += blocked ? 0 : 1;
  }
  return visible;
}

double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

Eigen::Isometry3d LookAt(const Vector3d& eye, const Vector3d& target, double roll) {
  Vector3d forward = target - eye;
  forward = forward.norm() > 1e-9 ? forward.normalized() : Vector3d::UnitX();
  Vector3d right = forward.cross(Vector3d::UnitZ());
  right = right.norm() > 1e-6 ? right.normalized() : Vector3d::UnitX();
  const Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = forward;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r * Eigen::AngleAxisd(roll, Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = eye;
  return pose;
}

}  // namespace

CameraPath::CameraPath(const SceneModel& model, uint64_t seed, int video_idx, double duration_s)
    : center_(model.walk_center_m), radius_(model.walk_radius_m), duration_s_(duration_s) {
  Rng rng(seed, 0xca11ull + static_cast<uint64_t>(video_idx));
  start_angle_ = rng.Uniform(0, 2 * M_PI);
  turn_sign_ = video_idx % 2 == 0 ? 1.0 : -1.0;
  for (double& p : phase_) p = rng.Uniform(0, 2 * M_PI);
  height_m_ = rng.Uniform(1.3, 1.5);

  std::vector<Group> groups = GroupElements(model);
  if (groups.empty()) return;
  if (video_idx % 2 == 1) std::reverse(groups.begin(), groups.end());
  std::rotate(groups.begin(), groups.begin() + static_cast<long>(rng.Index(groups.size())),
              groups.end());
  const double reach = rng.Uniform(0.9, 1.1);  // this operator's habit
  for (const Group& g : groups) {
    Stop stop{Vector3d::Zero(), g.target};
    // Nobody films square on: each stop looks at its group up to 25 degrees off its normal
    // (square-on views also show the sides of handles exactly edge-on).
    const double off = rng.Uniform(-0.45, 0.45);
    const Vector2d facing(std::cos(off) * g.facing.x() - std::sin(off) * g.facing.y(),
                          std::sin(off) * g.facing.x() + std::cos(off) * g.facing.y());
    // The nearest viewpoint that sees the most of the group.
    int best_visible = 0;
    for (double d : {0.7, 0.9, 1.2, 1.5, 1.9, 2.4}) {
      d *= reach;
      const Vector3d eye(g.target.x() + d * facing.x(), g.target.y() + d * facing.y(),
                         std::clamp(g.target.z() + 0.35 + 0.15 * d, 1.0, 1.7));
      const int visible = VisibleElements(model, g, eye);
      if (visible > best_visible) {
        best_visible = visible;
        stop.eye_m = eye;
      }
      if (visible == static_cast<int>(g.elements.size())) break;
    }
    const bool found = best_visible > 0;
    if (!found) {  // film it from the free floor, towards the group
      const Vector2d dir = (g.target.head<2>() - center_).normalized();
      stop.eye_m = Vector3d(center_.x() + 0.5 * radius_.x() * dir.x(),
                            center_.y() + 0.5 * radius_.y() * dir.y(), height_m_);
    }
    stops_.push_back(stop);
  }
}

Eigen::Isometry3d CameraPath::EllipsePose(double u) const {
  const double angle = start_angle_ + turn_sign_ * 2 * M_PI * u;
  const double wob = 0.05 * std::sin(2 * M_PI * 3.1 * u + phase_[0]);
  const Vector3d position(center_.x() + (radius_.x() + wob) * std::cos(angle),
                          center_.y() + (radius_.y() + wob) * std::sin(angle),
                          height_m_ + 0.06 * std::sin(2 * M_PI * 2.3 * u + phase_[1]));
  // Look outwards, swaying left/right and up/down like a person scanning the room.
  const double yaw = angle + 0.35 * std::sin(2 * M_PI * 4.0 * u + phase_[2]);
  const double pitch = -0.38 + 0.22 * std::sin(2 * M_PI * 5.0 * u + phase_[3]);
  const double roll = 0.04 * std::sin(2 * M_PI * 2.0 * u + phase_[4]);
  const Vector3d forward(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                         std::sin(pitch));
  return LookAt(position, position + forward, roll);
}

Eigen::Isometry3d CameraPath::RoomFromCam(double t_s) const {
  const double u = std::clamp(t_s / std::max(1e-6, duration_s_), 0.0, 1.0);  // over the video
  if (stops_.empty()) return EllipsePose(u);
  const size_t n = stops_.size();
  const double x = u * static_cast<double>(n);
  const size_t k = std::min(n - 1, static_cast<size_t>(x));
  const Stop& from = stops_[k];
  const Stop& to = stops_[std::min(n - 1, k + 1)];
  const double s = Smoothstep((x - static_cast<double>(k) - kDwellShare) / (1 - kDwellShare));
  // Move on along a curve bent towards the free floor centre (not straight through furniture).
  const Vector3d via(center_.x(), center_.y(), 0.5 * (from.eye_m.z() + to.eye_m.z()));
  const Vector3d control =
      0.5 * (from.eye_m + to.eye_m) + 0.6 * (via - 0.5 * (from.eye_m + to.eye_m));
  Vector3d eye = (1 - s) * (1 - s) * from.eye_m + 2 * (1 - s) * s * control + s * s * to.eye_m;
  Vector3d target = (1 - s) * from.target_m + s * to.target_m;
  // Hand-held: slow sway of the hands and the gaze, in seconds (independent of the tour length).
  eye += Vector3d(0.03 * std::sin(2 * M_PI * 0.31 * t_s + phase_[0]),
                  0.03 * std::sin(2 * M_PI * 0.23 * t_s + phase_[1]),
                  0.02 * std::sin(2 * M_PI * 0.37 * t_s + phase_[2]));
  target += Vector3d(0.05 * std::sin(2 * M_PI * 0.41 * t_s + phase_[3]),
                     0.05 * std::sin(2 * M_PI * 0.29 * t_s + phase_[4]),
                     0.04 * std::sin(2 * M_PI * 0.47 * t_s + phase_[5]));
  const double roll = 0.04 * std::sin(2 * M_PI * 0.2 * t_s + phase_[6]);
  return LookAt(eye, target, roll);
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
