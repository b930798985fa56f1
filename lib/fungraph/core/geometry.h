#pragma once
// Small geometric value types shared by every room.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>

namespace fungraph {

// Axis-aligned image box in continuous pixel coordinates, [x_min, x_max) x [y_min, y_max).
struct Box2d {
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;  // px

  double width() const { return std::max(0.0, x_max - x_min); }
  double height() const { return std::max(0.0, y_max - y_min); }
  double area() const { return width() * height(); }
  bool empty() const { return x_max <= x_min || y_max <= y_min; }
  bool operator==(const Box2d&) const = default;
};

inline Box2d Intersection(const Box2d& a, const Box2d& b) {
  return {std::max(a.x_min, b.x_min), std::max(a.y_min, b.y_min), std::min(a.x_max, b.x_max),
          std::min(a.y_max, b.y_max)};
}

inline double IoU(const Box2d& a, const Box2d& b) {
  const double inter = Intersection(a, b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Fraction of `inner`'s area that lies inside `outer` (0 for an empty `inner`).
inline double FractionInside(const Box2d& inner, const Box2d& outer) {
  const double area = inner.area();
  return area > 0 ? Intersection(inner, outer).area() / area : 0.0;
}

// Oriented 3D box: `world_from_box` maps box coordinates (centred, axes = box axes) to the world.
struct OrientedBox3d {
  Eigen::Isometry3d world_from_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d extent_m = Eigen::Vector3d::Zero();  // full side lengths along the box axes

  Eigen::Vector3d center() const { return world_from_box.translation(); }
  std::array<Eigen::Vector3d, 8> Corners() const {
    std::array<Eigen::Vector3d, 8> corners;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d sign((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
      corners[i] = world_from_box * sign.cwiseProduct(extent_m);
    }
    return corners;
  }
  bool Contains(const Eigen::Vector3d& p_in_world, double margin_m = 0) const {
    const Eigen::Vector3d p = world_from_box.inverse() * p_in_world;
    return (p.cwiseAbs().array() <= (0.5 * extent_m.array() + margin_m)).all();
  }
};

}  // namespace fungraph
