// SceneFun3D-style task descriptions with disambiguation by position and parent.
#include <algorithm>
#include <cmath>
#include <map>

#include "fungraph/synth/presets.h"

namespace fungraph::synth {

namespace {

using Eigen::Vector3d;

// Position of an element in its parent's box frame (x to the right seen from the room, z up).
Vector3d InParent(const SceneModel& m, const ElementSpec& e) {
  if (e.parent_object < 0) return e.center_room;
  return m.objects[e.parent_object].box_room.world_from_box.inverse() * e.center_room;
}

std::string Ordinal(int k) {
  static const char* kWords[] = {"first", "second", "third", "fourth", "fifth", "sixth"};
  return k < 6 ? kWords[k] : std::to_string(k + 1) + "th";
}

// Rank words for `n` distinct positions along one axis, `rank` 0 = top (or left).
std::string RankWord(int rank, int n, bool vertical) {
  if (n <= 1) return "";
  const char* first = vertical ? "top" : "left";
  const char* last = vertical ? "bottom" : "right";
  if (rank == 0) return vertical || n == 2 ? first : "leftmost";
  if (rank == n - 1) return vertical || n == 2 ? last : "rightmost";
  if (n == 3) return "middle";
  return Ordinal(rank) + (vertical ? " from the top" : " from the left");
}

// Distinct sorted values, merging values closer than `tol`.
std::vector<double> Levels(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double x : v)
    if (out.empty() || x - out.back() > tol) out.push_back(x);
  return out;
}

int LevelOf(const std::vector<double>& levels, double x, double tol) {
  for (size_t i = 0; i < levels.size(); ++i)
    if (std::abs(x - levels[i]) <= tol + 1e-9) return static_cast<int>(i);
  return 0;
}

// "top left", "bottom", "" for the element among same-kind siblings on the same parent.
std::string PositionQualifier(const SceneModel& m, int idx) {
  const ElementSpec& e = m.elements[idx];
  std::vector<int> siblings;
  for (size_t i = 0; i < m.elements.size(); ++i)
    if (m.elements[i].kind == e.kind && m.elements[i].parent_object == e.parent_object)
      siblings.push_back(static_cast<int>(i));
  if (siblings.size() <= 1) return "";
  constexpr double kTol = 0.04;
  std::vector<double> zs;
  for (int s : siblings) zs.push_back(-InParent(m, m.elements[s]).z());  // top first
  const auto rows = Levels(zs, kTol);
  const Vector3d p = InParent(m, e);
  const int row = LevelOf(rows, -p.z(), kTol);
  std::vector<double> xs;
  for (int s : siblings) {
    const Vector3d q = InParent(m, m.elements[s]);
    if (LevelOf(rows, -q.z(), kTol) == row) xs.push_back(q.x());
  }
  const auto cols = Levels(xs, kTol);
  const int col = LevelOf(cols, p.x(), kTol);
  std::string word = RankWord(row, static_cast<int>(rows.size()), true);
  const std::string col_word = RankWord(col, static_cast<int>(cols.size()), false);
  if (!col_word.empty()) word += (word.empty() ? "" : " ") + col_word;
  return word;
}

// Name of the furniture piece nearest to a wall fixture (distance to its box surface).
std::string NearestObjectName(const SceneModel& m, const ElementSpec& e) {
  double best = 1e9;
  std::string name = "wall";
  for (const auto& o : m.objects) {
    if (o.label == "wall" || o.label == "floor" || o.label == "ceiling" || o.is_exclude) continue;
    const Vector3d p = o.box_room.world_from_box.inverse() * e.center_room;
    const Vector3d outside = (p.cwiseAbs() - 0.5 * o.box_room.extent_m).cwiseMax(0.0);
    const double d = outside.norm();
    if (d < best) best = d, name = o.name;
  }
  return name;
}

// "top" + "drawer" -> "top drawer"; "second from the left" + "burner" ->
// "second burner from the left".
std::string Join(const std::string& q, const std::string& noun) {
  if (q.empty()) return noun;
  const size_t from = q.find(" from the ");
  if (from != std::string::npos) return q.substr(0, from) + " " + noun + q.substr(from);
  return q + " " + noun;
}

}  // namespace

void DescribeTasks(SceneModel& m) {
  for (size_t i = 0; i < m.elements.size(); ++i) {
    ElementSpec& e = m.elements[i];
    const bool on_wall = e.parent_object >= 0 && m.objects[e.parent_object].label == "wall";
    const std::string parent =
        e.parent_object >= 0 ? m.objects[e.parent_object].name : std::string("room");
    const std::string q = on_wall ? "" : PositionQualifier(m, static_cast<int>(i));
    const std::string near = on_wall ? NearestObjectName(m, e) : "";
    std::string text;
    if (on_wall) {
      e.name = e.kind + " next to the " + near;
    } else {
      e.name = Join(q, e.kind) + " of the " + parent;
    }
    const std::string& k = e.kind;
    if (e.part == "room door") {
      text = "Open the door of the room";
    } else if (k == "drawer handle" || k == "drawer knob") {
      text = "Open the " + Join(q, "drawer") + " of the " + parent;
    } else if (k == "door handle" || k == "door knob") {
      text = "Open the " + Join(q, "door") + " of the " + parent;
    } else if (k == "light switch") {
      text = "Turn on the light by the " + near;
    } else if (k == "socket") {
      text = "Plug the phone charger into the socket next to the " + near;
    } else if (k == "plug") {
      text = "Unplug the " + e.part.substr(std::string("plug of the ").size()) +
             " from the socket next to the " + near;
    } else if (k == "stove knob") {
      text = "Turn on the " + Join(q, "burner") + " of the stove";
    } else if (k == "oven knob") {
      text = q == "left" || q == "leftmost"
                 ? "Select the oven mode with the left knob"
                 : "Set the oven temperature with the " + Join(q, "knob");
    } else if (k == "tap handle") {
      text = "Turn on the tap of the " + parent;
    } else if (k == "pedal") {
      text = "Open the lid of the " + parent + " with the foot pedal";
    } else if (k == "flush button") {
      text = "Flush the toilet";
    } else if (k == "thermostat dial") {
      text = "Turn up the heating with the thermostat";
    } else if (k == "number pad") {
      text = "Type the number on the keyboard's number pad";
    } else if (k == "remote power button") {
      text = "Turn on the TV with the remote";
    } else if (k == "lamp switch") {
      text = "Turn on the " + parent;
    } else if (e.part == "fridge door") {
      text = "Open the fridge";
    } else if (e.part == "freezer door") {
      text = "Open the freezer";
    } else if (e.part == "oven door") {
      text = "Open the oven";
    } else if (e.part == "mirror door") {
      text = "Open the mirror cabinet";
    } else {
      text = "Use the " + e.name;
    }
    m.tasks.push_back({text, {static_cast<int>(i)}});
  }
}

}  // namespace fungraph::synth
