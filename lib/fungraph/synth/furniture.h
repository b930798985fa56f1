#pragma once
// Furniture and fixtures of real proportions, built into a SceneModel. Every piece is placed with
// a local frame: x to the right as seen from the room, y away from the viewer (into the wall the
// piece stands against), z up; origin at the front-bottom-left corner on the floor.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "fungraph/core/random.h"
#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

// Room shell: floor, four walls (inner faces), ceiling. Walls are numbered counter-clockwise:
// 0 at y = 0, 1 at x = 0, 2 at y = D, 3 at x = W (seen from inside, each runs left to right).
struct RoomShell {
  double size_x_m = 3, size_y_m = 3, height_m = 2.6;
  int floor = -1, ceiling = -1;
  int walls[4] = {-1, -1, -1, -1};
  double WallLength(int wall) const { return wall % 2 == 0 ? size_x_m : size_y_m; }
  // Frame of a piece standing against `wall` at `offset_m` from the wall's left end (seen from
  // inside), with its front `depth_m` in front of the wall.
  Eigen::Isometry3d PieceFrame(int wall, double offset_m, double depth_m,
                               double elevation_m = 0) const;
};

struct Palette {
  uint16_t wall, floor, ceiling, cabinet_body, cabinet_front, countertop, metal, dark_plastic,
      white_plastic, glass, wood, fabric, steel, black, ceramic;
};

class FurnitureKit {
 public:
  FurnitureKit(SceneModel& model, uint64_t seed);

  SceneModel& model() { return model_; }
  Rng& rng() { return rng_; }
  const Palette& palette() const { return palette_; }
  const RoomShell& room() const { return room_; }

  RoomShell& AddRoom(double width_m, double depth_m, double height_m);

  // A closed box object (bed base, table top); returns the object index.
  int AddBoxObject(const Eigen::Isometry3d& room_from_local, const std::string& object_id,
                   const std::string& label, const std::string& name, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, uint16_t material, bool in_3dod,
                   unsigned faces = MeshBuilder::kAllFaces);
  // Adds geometry to an existing object and grows its box.
  void AddBoxToObject(int object, const Eigen::Isometry3d& room_from_local,
                      const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, uint16_t material,
                      unsigned faces = MeshBuilder::kAllFaces);
  void AddCylinderToObject(int object, const Eigen::Isometry3d& room_from_local,
                           const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                           double radius_m, double length_m, uint16_t material);

  enum class Front { kDrawer, kDoorLeftHinge, kDoorRightHinge, kDoorPair, kOpen };
  enum class Handle { kBar, kKnob };
  struct FrontRow {
    FrontRow(double height, Front front_kind, int n_columns = 1, int handle_kind = -1,
             std::string part_name = {}, int front_material = -1)
        : height_m(height),
          kind(front_kind),
          columns(n_columns),
          handle(handle_kind),
          part(std::move(part_name)),
          material(front_material) {}
    double height_m = 0.2;
    Front kind = Front::kDrawer;
    int columns = 1;    // drawers side by side
    int handle = -1;    // -1: the cabinet's handle kind; else static_cast<int>(Handle)
    std::string part;   // overrides the cabinet's part names for this row ("freezer door")
    int material = -1;  // front material of this row; -1: the cabinet's
  };
  struct CabinetSpec {
    std::string object_id, label = "cabinet", name;
    double width_m = 0.6, depth_m = 0.55, height_m = 0.85, elevation_m = 0, plinth_m = 0.08;
    std::vector<FrontRow> rows;  // top to bottom; remaining height goes to the last row
    Handle handle = Handle::kBar;
    bool against_wall = true;
    int body_material = -1, front_material = -1, handle_material = -1;  // -1: palette default
    std::string front_part = "";  // overrides "drawer"/"door" in element parts ("freezer door")
    bool vertical_door_bar = true;
  };
  // Carcass + fronts (part of the object) + one handle element per front; returns the object.
  int AddCabinet(const Eigen::Isometry3d& room_from_local, const CabinetSpec& spec);

  // A box-shaped element (button, pad, pedal) on `object`, facing `facing_local`.
  int AddBoxElement(int object, const Eigen::Isometry3d& room_from_local, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi, Affordance label, const std::string& kind,
                    const std::string& part, uint16_t material,
                    const Eigen::Vector3d& facing_local = -Eigen::Vector3d::UnitY());
  // A cylinder element (push button, knob on a top surface) along `axis` from `base`.
  int AddCylinderElement(int object, const Eigen::Isometry3d& room_from_local,
                         const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius_m,
                         double length_m, Affordance label, const std::string& kind,
                         const std::string& part, uint16_t material);
  // Handle element on an object's front face (local y = y_front, pointing -y).
  int AddBarHandle(int object, const Eigen::Isometry3d& room_from_local,
                   const Eigen::Vector3d& center, bool vertical, double length_m,
                   const std::string& kind, const std::string& part, uint16_t material);
  int AddKnob(int object, const Eigen::Isometry3d& room_from_local, const Eigen::Vector3d& center,
              double radius_m, double length_m, Affordance label, const std::string& kind,
              const std::string& part, uint16_t material);

  // Wall fixtures: centred at height z on `wall`, `offset_m` from its left end.
  int AddLightSwitch(int wall, double offset_m, double z_m);
  // Double socket: returns the socket element; when `plugged`, the right outlet holds a plug
  // (an `unplug` element sharing points with the socket annotation); `appliance` names it.
  int AddSocket(int wall, double offset_m, double z_m, bool plugged, const std::string& appliance,
                int* plug_element = nullptr);
  // Thermostat body (an object) with a rotary dial element; returns the dial element.
  int AddThermostat(int wall, double offset_m, double z_m);
  // Room door with a lever handle (hook_turn); returns the door object.
  int AddDoor(int wall, double offset_m, bool hinge_left);
  // Window: frame + glass (glass is an `exclude` object); adds outside points behind it.
  int AddWindow(int wall, double offset_m, double sill_m, double width_m, double height_m);

  // Marks a motion for door/drawer fronts: element moves with a front hinged at `hinge_local`.
  void SetDoorMotion(int element, const Eigen::Isometry3d& room_from_local,
                     const Eigen::Vector3d& hinge_local);
  void SetDrawerMotion(int element, const Eigen::Isometry3d& room_from_local);

  uint16_t Material(float r, float g, float b, Pattern pattern = Pattern::kPlain,
                    float scale_m = 0.1f);
  // Random colour near (r, g, b).
  uint16_t VariedMaterial(float r, float g, float b, float spread, Pattern pattern,
                          float scale_m = 0.1f);

 private:
  void GrowBox(int object, const Eigen::Isometry3d& room_from_local, const Eigen::Vector3d& lo,
               const Eigen::Vector3d& hi);
  SceneModel& model_;
  Rng rng_;
  Palette palette_{};
  RoomShell room_;
  // Local axis-aligned bounds per object (frame of the first geometry), to keep boxes tight.
  struct LocalBounds {
    Eigen::Isometry3d room_from_local = Eigen::Isometry3d::Identity();
    Eigen::AlignedBox3d bounds;
  };
  std::vector<LocalBounds> bounds_;
};

}  // namespace fungraph::synth
