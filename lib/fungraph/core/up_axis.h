#pragma once
// The world's up direction, said one way everywhere (graph relations, element naming, query):
// one of "x", "y", "z", "-x", "-y", "-z" (SceneFun3D laser scans are "z"; camera-like worlds such
// as 7-Scenes are "-y").

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fungraph {

struct UpAxis {
  int axis = 2;       // 0, 1, 2: x, y, z
  double sign = 1.0;  // +1 or -1
  // The two horizontal axes, in cyclic order after `axis`.
  int horizontal0() const { return (axis + 1) % 3; }
  int horizontal1() const { return (axis + 2) % 3; }
  Eigen::Vector3d vector() const {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    v[axis] = sign;
    return v;
  }
};

// The accepted names, for option checks (OneOf) and messages.
const std::vector<std::string>& UpAxisNames();
// nullopt for anything but one of UpAxisNames().
std::optional<UpAxis> ParseUpAxis(std::string_view name);

}  // namespace fungraph
