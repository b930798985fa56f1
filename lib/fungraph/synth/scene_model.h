#pragma once
// The scene model every synthetic asset is derived from: triangle meshes in a room frame (metres,
// z up, floor at z = 0, room corner at the origin), each triangle tagged with the object or
// functional element it belongs to and a material. The laser scan samples these triangles, the
// renderer rasterises them, the annotations are the scan points that fall on an element's
// triangles, so all files agree by construction.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "fungraph/core/geometry.h"

namespace fungraph::synth {

// Surface appearance: base colour and a procedural pattern, shared by scan colours (albedo only)
// and rendered frames (albedo x shading).
enum class Pattern : uint8_t { kPlain, kWood, kTiles, kPlaster, kMetal, kGlass, kFabric };

struct Material {
  Eigen::Vector3f albedo_rgb{0.8f, 0.8f, 0.8f};  // linear-ish RGB in [0, 1]
  Pattern pattern = Pattern::kPlain;
  float pattern_scale_m = 0.1f;  // characteristic size of the pattern (tile size, grain spacing)
};

// Owner of a triangle: an object (walls and floor are objects too) or a functional element.
struct Owner {
  bool is_element = false;
  uint32_t idx = 0;  // into SceneModel::objects or SceneModel::elements
};

struct Triangle {
  Eigen::Vector3d a, b,
      c;  // room frame, counter-clockwise seen from outside (normal = (b-a)x(c-a))
  Owner owner;
  uint16_t material_idx = 0;
  bool scanned = true;  // false for surfaces a laser scanner cannot see (none so far)
};

// How an element moves when operated (SceneFun3D motions.json): "trans" along `dir`, or "rot"
// about the axis `dir` through `origin_room`.
struct ElementMotion {
  std::string type;  // "trans" or "rot"
  Eigen::Vector3d dir_room{0, 0, 1};
  Eigen::Vector3d origin_room{0, 0, 0};
  bool origin_on_parent = false;  // origin (e.g. a door hinge) lies on the parent, not the element
};

struct ObjectSpec {
  std::string object_id;    // "cabinet_0", "wall_2"
  std::string label;        // ARKitScenes-style class ("cabinet", "refrigerator") or "wall"
  std::string name;         // contextual name used in task texts ("base cabinet by the window")
  OrientedBox3d box_room;   // tight oriented box, room frame
  bool in_3dod = false;     // listed in <video>_3dod_annotation.json (furniture, not walls)
  bool is_exclude = false;  // its scan points form an `exclude` annotation (window, mirror)
};

struct ElementSpec {
  std::string kind;  // "drawer handle", "door knob", "light switch", "socket", ...
  Affordance label = Affordance::kRotate;
  int parent_object = -1;  // index into objects
  std::string part;        // what the element operates: "drawer", "door", "freezer door", ...
  std::string name;        // contextual name ("top drawer handle of the dresser"), set by
                           // DescribeTasks
  Eigen::Vector3d center_room{0, 0, 0};
  Eigen::Vector3d facing_room{0, -1, 0};  // outward normal of the surface it sits on
  ElementMotion motion;
  // Another element whose scan points within `share_radius_m` of this one's triangles are also
  // annotated as this element (a socket annotation covering the plug inserted in it).
  int shares_with = -1;
  double share_radius_m = 0;
};

struct TaskSpec {
  std::string text;
  std::vector<int> elements;  // indices into SceneModel::elements
};

struct SceneModel {
  std::string preset;
  Eigen::Vector3d room_size_m{3, 3, 2.6};  // x, y extent and ceiling height
  std::vector<Material> materials;
  std::vector<ObjectSpec> objects;
  std::vector<ElementSpec> elements;
  std::vector<Triangle> triangles;
  std::vector<TaskSpec> tasks;
  // Extra scan-only points outside the room (seen through the window by a real scanner); they
  // are written to the scan and marked as cropped in crop_mask.npy.
  std::vector<Eigen::Vector3d> outside_points_room;
  std::vector<Eigen::Vector3f> outside_colors_rgb;
  // Camera path hints: centre and half-extent of the free floor area the camera moves through.
  Eigen::Vector2d walk_center_m{1.5, 1.5};
  Eigen::Vector2d walk_radius_m{0.5, 0.5};

  uint16_t AddMaterial(const Material& m);
  int AddObject(ObjectSpec spec);
  int AddElement(ElementSpec spec);
  // Instance id written to instance images: 1 + object idx, or 1 + #objects + element idx.
  uint16_t InstanceId(const Owner& owner) const;
};

// Builds meshes in a local frame (`room_from_local`) and appends them to a SceneModel.
class MeshBuilder {
 public:
  MeshBuilder(SceneModel& model, Eigen::Isometry3d room_from_local, Owner owner,
              uint16_t material_idx)
      : model_(model), room_from_local_(room_from_local), owner_(owner), material_(material_idx) {}

  // Face bits for AddBox: which faces to emit (faces against a wall or the floor are left out).
  enum Face : unsigned {
    kMinX = 1,
    kMaxX = 2,
    kMinY = 4,
    kMaxY = 8,
    kMinZ = 16,
    kMaxZ = 32,
    kAllFaces = 63
  };
  // Axis-aligned box in local coordinates [lo, hi], outward-facing triangles.
  void AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, unsigned faces = kAllFaces);
  // Closed cylinder around local axis `axis` (unit) from `base` to base + length * axis.
  void AddCylinder(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius_m,
                   double length_m, int segments, bool cap_base = true, bool cap_top = true);
  // Flat quad a, b, c, d (counter-clockwise seen from the side it faces).
  void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
               const Eigen::Vector3d& d);
  void AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

  MeshBuilder With(Owner owner, uint16_t material_idx) const {
    return MeshBuilder(model_, room_from_local_, owner, material_idx);
  }
  const Eigen::Isometry3d& room_from_local() const { return room_from_local_; }

 private:
  SceneModel& model_;
  Eigen::Isometry3d room_from_local_;
  Owner owner_;
  uint16_t material_;
};

}  // namespace fungraph::synth
