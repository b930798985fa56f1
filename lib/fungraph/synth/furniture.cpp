#include "fungraph/synth/furniture.h"

#include <algorithm>
#include <cmath>

namespace fungraph::synth {

namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

}  // namespace

Isometry3d RoomShell::PieceFrame(int wall, double offset_m, double depth_m,
                                 double elevation_m) const {
  const double W = size_x_m, D = size_y_m;
  Vector3d a, r;
  switch (wall) {
    case 0:
      a = {W, 0, 0}, r = {-1, 0, 0};
      break;
    case 1:
      a = {0, 0, 0}, r = {0, 1, 0};
      break;
    case 2:
      a = {0, D, 0}, r = {1, 0, 0};
      break;
    default:
      a = {W, D, 0}, r = {0, -1, 0};
      break;
  }
  const Vector3d up = Vector3d::UnitZ();
  const Vector3d f = up.cross(r);  // into the wall
  Isometry3d frame = Isometry3d::Identity();
  frame.linear().col(0) = r;
  frame.linear().col(1) = f;
  frame.linear().col(2) = up;
  frame.translation() = a + offset_m * r - depth_m * f + elevation_m * up;
  return frame;
}

FurnitureKit::FurnitureKit(SceneModel& model, uint64_t seed) : model_(model), rng_(seed, 0x5eed) {
  // Palette: colours vary with the seed around realistic interior finishes.
  palette_.wall = VariedMaterial(0.86f, 0.84f, 0.80f, 0.05f, Pattern::kPlaster, 0.05f);
  palette_.floor = VariedMaterial(0.55f, 0.40f, 0.27f, 0.08f, Pattern::kWood, 0.12f);
  palette_.ceiling = Material(0.93f, 0.93f, 0.92f, Pattern::kPlaster, 0.05f);
  palette_.cabinet_body = VariedMaterial(0.90f, 0.89f, 0.86f, 0.04f, Pattern::kPlain);
  palette_.cabinet_front = VariedMaterial(0.60f, 0.48f, 0.36f, 0.15f, Pattern::kWood, 0.04f);
  palette_.countertop = VariedMaterial(0.35f, 0.34f, 0.33f, 0.10f, Pattern::kPlaster, 0.02f);
  palette_.metal = Material(0.72f, 0.72f, 0.74f, Pattern::kMetal, 0.02f);
  palette_.dark_plastic = Material(0.12f, 0.12f, 0.13f, Pattern::kPlain);
  palette_.white_plastic = Material(0.95f, 0.95f, 0.93f, Pattern::kPlain);
  palette_.glass = Material(0.55f, 0.70f, 0.85f, Pattern::kGlass, 0.5f);
  palette_.wood = VariedMaterial(0.62f, 0.45f, 0.30f, 0.10f, Pattern::kWood, 0.06f);
  palette_.fabric = VariedMaterial(0.45f, 0.50f, 0.62f, 0.20f, Pattern::kFabric, 0.01f);
  palette_.steel = Material(0.80f, 0.81f, 0.83f, Pattern::kMetal, 0.01f);
  palette_.black = Material(0.05f, 0.05f, 0.06f, Pattern::kPlain);
  palette_.ceramic = Material(0.96f, 0.96f, 0.97f, Pattern::kPlain);
}

uint16_t FurnitureKit::Material(float r, float g, float b, Pattern pattern, float scale_m) {
  synth::Material m;
  m.albedo_rgb = {r, g, b};
  m.pattern = pattern;
  m.pattern_scale_m = scale_m;
  return model_.AddMaterial(m);
}

uint16_t FurnitureKit::VariedMaterial(float r, float g, float b, float spread, Pattern pattern,
                                      float scale_m) {
  const auto jitter = [&](float c) {
    return std::clamp(c + spread * static_cast<float>(rng_.Uniform(-1, 1)), 0.02f, 0.98f);
  };
  return Material(jitter(r), jitter(g), jitter(b), pattern, scale_m);
}

RoomShell& FurnitureKit::AddRoom(double width_m, double depth_m, double height_m) {
  room_.size_x_m = width_m;
  room_.size_y_m = depth_m;
  room_.height_m = height_m;
  model_.room_size_m = {width_m, depth_m, height_m};
  const Isometry3d id = Isometry3d::Identity();
  room_.floor = AddBoxObject(id, "floor_0", "floor", "floor", {0, 0, -0.05}, {width_m, depth_m, 0},
                             palette_.floor, false, MeshBuilder::kMaxZ);
  room_.ceiling = AddBoxObject(id, "ceiling_0", "ceiling", "ceiling", {0, 0, height_m},
                               {width_m, depth_m, height_m + 0.05}, palette_.ceiling, false,
                               MeshBuilder::kMinZ);
  for (int w = 0; w < 4; ++w) {
    const Isometry3d frame = room_.PieceFrame(w, 0, 0);
    room_.walls[w] = AddBoxObject(
        frame, "wall_" + std::to_string(w), "wall", "wall " + std::to_string(w), {0, 0, 0},
        {room_.WallLength(w), 0.1, height_m}, palette_.wall, false, MeshBuilder::kMinY);
  }
  return room_;
}

void FurnitureKit::GrowBox(int object, const Isometry3d& room_from_local, const Vector3d& lo,
                           const Vector3d& hi) {
  if (bounds_.size() <= static_cast<size_t>(object)) bounds_.resize(object + 1);
  LocalBounds& b = bounds_[object];
  if (b.bounds.isEmpty()) b.room_from_local = room_from_local;
  const Isometry3d box_from_local = b.room_from_local.inverse() * room_from_local;
  for (int i = 0; i < 8; ++i) {
    const Vector3d c(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
    b.bounds.extend(box_from_local * c);
  }
  OrientedBox3d& box = model_.objects[object].box_room;
  box.world_from_box = b.room_from_local;
  box.world_from_box.translation() = b.room_from_local * b.bounds.center();
  box.extent_m = b.bounds.sizes();
}

int FurnitureKit::AddBoxObject(const Isometry3d& room_from_local, const std::string& object_id,
                               const std::string& label, const std::string& name,
                               const Vector3d& lo, const Vector3d& hi, uint16_t material,
                               bool in_3dod, unsigned faces) {
  ObjectSpec spec;
  spec.object_id = object_id;
  spec.label = label;
  spec.name = name;
  spec.in_3dod = in_3dod;
  const int idx = model_.AddObject(spec);
  AddBoxToObject(idx, room_from_local, lo, hi, material, faces);
  return idx;
}

void FurnitureKit::AddBoxToObject(int object, const Isometry3d& room_from_local, const Vector3d& lo,
                                  const Vector3d& hi, uint16_t material, unsigned faces) {
  MeshBuilder(model_, room_from_local, Owner{false, static_cast<uint32_t>(object)}, material)
      .AddBox(lo, hi, faces);
  GrowBox(object, room_from_local, lo, hi);
}

void FurnitureKit::AddCylinderToObject(int object, const Isometry3d& room_from_local,
                                       const Vector3d& base, const Vector3d& axis, double radius_m,
                                       double length_m, uint16_t material) {
  MeshBuilder(model_, room_from_local, Owner{false, static_cast<uint32_t>(object)}, material)
      .AddCylinder(base, axis, radius_m, length_m, 24);
  const Vector3d top = base + length_m * axis.normalized();
  const Vector3d r = Vector3d::Constant(radius_m);
  GrowBox(object, room_from_local, base.cwiseMin(top) - r, base.cwiseMax(top) + r);
}

namespace {

// Element bookkeeping shared by all handle kinds.
int NewElement(SceneModel& model, int parent, const Isometry3d& room_from_local,
               const Vector3d& center_local, Affordance label, const std::string& kind,
               const std::string& part) {
  ElementSpec e;
  e.kind = kind;
  e.label = label;
  e.parent_object = parent;
  e.part = part;
  e.center_room = room_from_local * center_local;
  e.facing_room = -room_from_local.linear().col(1);
  e.motion.type = "trans";
  e.motion.dir_room = room_from_local.linear().col(1);  // pushed into the surface
  e.motion.origin_room = e.center_room;
  return model.AddElement(e);
}

}  // namespace

int FurnitureKit::AddBarHandle(int object, const Isometry3d& room_from_local,
                               const Vector3d& center, bool vertical, double length_m,
                               const std::string& kind, const std::string& part,
                               uint16_t material) {
  const int e = NewElement(model_, object, room_from_local, center + Vector3d(0, -0.015, 0),
                           Affordance::kHookPull, kind, part);
  MeshBuilder mb(model_, room_from_local, Owner{true, static_cast<uint32_t>(e)}, material);
  const Vector3d along = vertical ? Vector3d::UnitZ() : Vector3d::UnitX();
  const Vector3d across = vertical ? Vector3d::UnitX() : Vector3d::UnitZ();
  const double t = 0.012;  // bar thickness
  const double standoff = 0.03;
  const Vector3d half_len = 0.5 * length_m * along;
  // The bar.
  {
    const Vector3d lo = center - half_len - 0.5 * t * across + Vector3d(0, -standoff - t, 0);
    const Vector3d hi = center + half_len + 0.5 * t * across + Vector3d(0, -standoff, 0);
    mb.AddBox(lo.cwiseMin(hi), lo.cwiseMax(hi));
  }
  // Two standoffs screwed into the front.
  for (double s : {-1.0, 1.0}) {
    const Vector3d c = center + s * (0.5 * length_m - 0.015) * along;
    const Vector3d lo = c - 0.4 * t * (along + across) + Vector3d(0, -standoff, 0);
    const Vector3d hi = c + 0.4 * t * (along + across);
    mb.AddBox(lo.cwiseMin(hi), lo.cwiseMax(hi), MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  }
  return e;
}

int FurnitureKit::AddKnob(int object, const Isometry3d& room_from_local, const Vector3d& center,
                          double radius_m, double length_m, Affordance label,
                          const std::string& kind, const std::string& part, uint16_t material) {
  const int e = NewElement(model_, object, room_from_local,
                           center + Vector3d(0, -0.5 * length_m, 0), label, kind, part);
  MeshBuilder mb(model_, room_from_local, Owner{true, static_cast<uint32_t>(e)}, material);
  // A neck, then a wider grip, so the knob is not a plain disc.
  mb.AddCylinder(center, -Vector3d::UnitY(), 0.55 * radius_m, 0.4 * length_m, 16, false, false);
  mb.AddCylinder(center - Vector3d(0, 0.4 * length_m, 0), -Vector3d::UnitY(), radius_m,
                 0.6 * length_m, 24);
  if (label == Affordance::kRotate) {
    model_.elements[e].motion.type = "rot";
    model_.elements[e].motion.dir_room = -room_from_local.linear().col(1);
    // A pointer ridge on the grip so the knob's angle is visible.
    mb.AddBox(center + Vector3d(-0.1 * radius_m, -length_m - 0.002, 0),
              center + Vector3d(0.1 * radius_m, -length_m, 0.9 * radius_m));
  } else {
    model_.elements[e].motion.dir_room = -room_from_local.linear().col(1);  // pulled out
  }
  return e;
}

int FurnitureKit::AddBoxElement(int object, const Isometry3d& room_from_local, const Vector3d& lo,
                                const Vector3d& hi, Affordance label, const std::string& kind,
                                const std::string& part, uint16_t material,
                                const Vector3d& facing_local) {
  const int e = NewElement(model_, object, room_from_local, 0.5 * (lo + hi), label, kind, part);
  MeshBuilder(model_, room_from_local, Owner{true, static_cast<uint32_t>(e)}, material)
      .AddBox(lo, hi);
  ElementSpec& spec = model_.elements[e];
  spec.facing_room = room_from_local.linear() * facing_local;
  spec.motion.dir_room = -spec.facing_room;  // pressed into the surface
  return e;
}

int FurnitureKit::AddCylinderElement(int object, const Isometry3d& room_from_local,
                                     const Vector3d& base, const Vector3d& axis, double radius_m,
                                     double length_m, Affordance label, const std::string& kind,
                                     const std::string& part, uint16_t material) {
  const Vector3d w = axis.normalized();
  const int e =
      NewElement(model_, object, room_from_local, base + 0.5 * length_m * w, label, kind, part);
  MeshBuilder(model_, room_from_local, Owner{true, static_cast<uint32_t>(e)}, material)
      .AddCylinder(base, w, radius_m, length_m, 24, false, true);
  ElementSpec& spec = model_.elements[e];
  spec.facing_room = room_from_local.linear() * w;
  spec.motion.dir_room =
      label == Affordance::kRotate ? spec.facing_room : Vector3d(-spec.facing_room);
  if (label == Affordance::kRotate) {
    spec.motion.type = "rot";
  }
  return e;
}

void FurnitureKit::SetDoorMotion(int element, const Isometry3d& room_from_local,
                                 const Vector3d& hinge_local) {
  ElementMotion& m = model_.elements[element].motion;
  m.type = "rot";
  m.dir_room = room_from_local.linear().col(2);
  m.origin_room = room_from_local * hinge_local;
  m.origin_on_parent = true;
}

void FurnitureKit::SetDrawerMotion(int element, const Isometry3d& room_from_local) {
  ElementMotion& m = model_.elements[element].motion;
  m.type = "trans";
  m.dir_room = -room_from_local.linear().col(1);
  m.origin_on_parent = false;
}

int FurnitureKit::AddCabinet(const Isometry3d& frame, const CabinetSpec& spec) {
  const uint16_t body = spec.body_material >= 0 ? spec.body_material : palette_.cabinet_body;
  const uint16_t front = spec.front_material >= 0 ? spec.front_material : palette_.cabinet_front;
  const uint16_t handle = spec.handle_material >= 0 ? spec.handle_material : palette_.metal;
  const double w = spec.width_m, d = spec.depth_m, z0 = spec.elevation_m, h = spec.height_m;
  unsigned faces = MeshBuilder::kAllFaces;
  if (spec.against_wall) faces &= ~MeshBuilder::kMaxY;
  if (z0 <= 0) faces &= ~MeshBuilder::kMinZ;
  const int obj = AddBoxObject(frame, spec.object_id, spec.label, spec.name, {0, 0, z0},
                               {w, d, z0 + h}, body, true, faces);
  // Plinth recess: a darker strip under the fronts.
  const double plinth = z0 <= 0 ? spec.plinth_m : 0.0;
  const double front_t = 0.018, gap = 0.003;
  double z_top = z0 + h - 0.01;
  const double usable = h - 0.01 - plinth;
  double assigned = 0;
  for (const auto& row : spec.rows) assigned += row.height_m;
  for (size_t r = 0; r < spec.rows.size(); ++r) {
    const FrontRow& row = spec.rows[r];
    double row_h = row.height_m;
    if (r + 1 == spec.rows.size()) row_h = std::max(0.05, usable - (assigned - row.height_m));
    const double z_lo = z_top - row_h;
    const uint16_t row_front = row.material >= 0 ? static_cast<uint16_t>(row.material) : front;
    const auto front_box = [&](double x_lo, double x_hi) {
      AddBoxToObject(obj, frame, {x_lo + gap, -front_t, z_lo + gap}, {x_hi - gap, 0, z_top - gap},
                     row_front, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
    };
    const double bar_len = [&](double span) {
      return std::clamp(0.45 * span, 0.08, 0.15);
    }(row.kind == Front::kDrawer ? w / row.columns : row_h);
    const double zc = 0.5 * (z_lo + z_top);
    const bool drawer = row.kind == Front::kDrawer;
    const std::string part = !row.part.empty()          ? row.part
                             : !spec.front_part.empty() ? spec.front_part
                             : drawer                   ? "drawer"
                                                        : "door";
    const Handle handle_kind = row.handle < 0 ? spec.handle : static_cast<Handle>(row.handle);
    const std::string kind = part + (handle_kind == Handle::kBar ? " handle" : " knob");
    const auto add_handle = [&](const Vector3d& c, bool vertical) {
      const Vector3d c_front = c + Vector3d(0, -front_t, 0);
      if (handle_kind == Handle::kBar)
        return AddBarHandle(obj, frame, c_front, vertical, bar_len, kind, part, handle);
      return AddKnob(obj, frame, c_front, 0.015, 0.025, Affordance::kPinchPull, kind, part, handle);
    };
    if (row.kind == Front::kOpen) {
      // Open shelf: no front, no element.
    } else if (drawer) {
      for (int c = 0; c < row.columns; ++c) {
        const double x_lo = w * c / row.columns, x_hi = w * (c + 1) / row.columns;
        front_box(x_lo, x_hi);
        const double zh = row_h > 0.25 ? z_top - 0.07 : zc;
        const int e = add_handle({0.5 * (x_lo + x_hi), 0, zh}, false);
        SetDrawerMotion(e, frame);
      }
    } else {
      const bool upper = z0 > 0.5;  // wall cabinets: handles near the bottom edge
      const double zh = upper ? z_lo + std::min(0.08, 0.3 * row_h)
                              : (row_h > 0.5 ? z_top - 0.04 - 0.5 * bar_len : zc);
      const auto door = [&](double x_lo, double x_hi, bool hinge_left) {
        front_box(x_lo, x_hi);
        const double xh = hinge_left ? x_hi - 0.045 : x_lo + 0.045;
        const int e = add_handle({xh, 0, zh}, spec.vertical_door_bar);
        SetDoorMotion(e, frame, {hinge_left ? x_lo : x_hi, -0.5 * front_t, zc});
      };
      if (row.kind == Front::kDoorPair) {
        door(0, 0.5 * w, true);
        door(0.5 * w, w, false);
      } else {
        door(0, w, row.kind == Front::kDoorLeftHinge);
      }
    }
    z_top = z_lo;
  }
  if (plinth > 0)
    AddBoxToObject(obj, frame, {0.01, 0.05, 0}, {w - 0.01, 0.06, plinth}, palette_.dark_plastic,
                   MeshBuilder::kMinY);
  return obj;
}

int FurnitureKit::AddLightSwitch(int wall, double offset_m, double z_m) {
  const Isometry3d frame = room_.PieceFrame(wall, offset_m, 0);
  const int e = NewElement(model_, room_.walls[wall], frame, {0, -0.008, z_m}, Affordance::kTipPush,
                           "light switch", "light");
  MeshBuilder mb(model_, frame, Owner{true, static_cast<uint32_t>(e)}, palette_.white_plastic);
  mb.AddBox({-0.04, -0.008, z_m - 0.04}, {0.04, 0, z_m + 0.04},
            MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  mb.With(Owner{true, static_cast<uint32_t>(e)}, palette_.ceramic)
      .AddBox({-0.015, -0.013, z_m - 0.025}, {0.015, -0.008, z_m + 0.025},
              MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  return e;
}

int FurnitureKit::AddSocket(int wall, double offset_m, double z_m, bool plugged,
                            const std::string& appliance, int* plug_element) {
  const Isometry3d frame = room_.PieceFrame(wall, offset_m, 0);
  const int e = NewElement(model_, room_.walls[wall], frame, {0, -0.008, z_m}, Affordance::kPlugIn,
                           "socket", "socket");
  MeshBuilder mb(model_, frame, Owner{true, static_cast<uint32_t>(e)}, palette_.white_plastic);
  mb.AddBox({-0.075, -0.008, z_m - 0.04}, {0.075, 0, z_m + 0.04},
            MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  // Two outlets with their pin holes (dark discs slightly proud of the plate).
  for (double x : {-0.037, 0.037}) {
    mb.With(Owner{true, static_cast<uint32_t>(e)}, palette_.ceramic)
        .AddCylinder({x, -0.008, z_m}, -Vector3d::UnitY(), 0.022, 0.003, 24, false, true);
    for (double dx : {-0.01, 0.01})
      mb.With(Owner{true, static_cast<uint32_t>(e)}, palette_.black)
          .AddCylinder({x + dx, -0.011, z_m}, -Vector3d::UnitY(), 0.0025, 0.001, 8, false, true);
  }
  if (plugged) {
    const int p = NewElement(model_, room_.walls[wall], frame, {0.037, -0.03, z_m},
                             Affordance::kUnplug, "plug", "plug of the " + appliance);
    model_.elements[p].motion.dir_room = -frame.linear().col(1);  // pulled out of the wall
    MeshBuilder pm(model_, frame, Owner{true, static_cast<uint32_t>(p)}, palette_.dark_plastic);
    pm.AddCylinder({0.037, -0.011, z_m}, -Vector3d::UnitY(), 0.019, 0.012, 24, false, true);
    pm.AddBox({0.037 - 0.012, -0.05, z_m - 0.02}, {0.037 + 0.012, -0.023, z_m + 0.02});
    // The socket annotation covers the plug where it enters the outlet (shared points).
    model_.elements[e].shares_with = p;
    model_.elements[e].share_radius_m = 0.012;
    if (plug_element) *plug_element = p;
  }
  return e;
}

int FurnitureKit::AddThermostat(int wall, double offset_m, double z_m) {
  const Isometry3d frame = room_.PieceFrame(wall, offset_m, 0);
  const int obj =
      AddBoxObject(frame, "thermostat_" + std::to_string(model_.objects.size()), "thermostat",
                   "thermostat", {-0.05, -0.02, z_m - 0.06}, {0.05, 0, z_m + 0.06},
                   palette_.white_plastic, false, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  return AddKnob(obj, frame, {0, -0.02, z_m}, 0.03, 0.015, Affordance::kRotate, "thermostat dial",
                 "heating", palette_.steel);
}

int FurnitureKit::AddDoor(int wall, double offset_m, bool hinge_left) {
  const Isometry3d frame = room_.PieceFrame(wall, offset_m, 0);
  const double w = 0.86, h = 2.03;
  const int obj = AddBoxObject(frame, "door_" + std::to_string(model_.objects.size()), "door",
                               "door", {0, -0.04, 0}, {w, 0, h}, palette_.wood, false,
                               MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY & ~MeshBuilder::kMinZ);
  // Frame trim around the door.
  AddBoxToObject(obj, frame, {-0.06, -0.015, 0}, {0, 0, h + 0.06}, palette_.white_plastic,
                 MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY & ~MeshBuilder::kMinZ);
  AddBoxToObject(obj, frame, {w, -0.015, 0}, {w + 0.06, 0, h + 0.06}, palette_.white_plastic,
                 MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY & ~MeshBuilder::kMinZ);
  AddBoxToObject(obj, frame, {0, -0.015, h}, {w, 0, h + 0.06}, palette_.white_plastic,
                 MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  const double xh = hinge_left ? w - 0.07 : 0.07;
  const double z = 1.02;
  const int e = NewElement(model_, obj, frame, {xh, -0.06, z}, Affordance::kHookTurn, "door handle",
                           "room door");
  MeshBuilder mb(model_, frame, Owner{true, static_cast<uint32_t>(e)}, palette_.steel);
  mb.AddCylinder({xh, -0.04, z}, -Vector3d::UnitY(), 0.026, 0.01, 24, false, true);
  mb.AddCylinder({xh, -0.05, z}, -Vector3d::UnitY(), 0.009, 0.04, 12, false, false);
  const double dir = hinge_left ? -1 : 1;  // lever points towards the hinge... away from the edge
  const double x0 = xh - 0.01 * dir, x1 = xh + 0.12 * dir;
  mb.AddBox({std::min(x0, x1), -0.1, z - 0.01}, {std::max(x0, x1), -0.08, z + 0.01});
  ElementMotion& m = model_.elements[e].motion;
  m.type = "rot";
  m.dir_room = frame.linear().col(1);  // lever turns about its spindle
  m.origin_room = frame * Vector3d(xh, -0.09, z);
  return obj;
}

int FurnitureKit::AddWindow(int wall, double offset_m, double sill_m, double width_m,
                            double height_m) {
  const Isometry3d frame = room_.PieceFrame(wall, offset_m, 0);
  const int frame_obj =
      AddBoxObject(frame, "window_" + std::to_string(model_.objects.size()), "window", "window",
                   {-0.05, -0.03, sill_m - 0.05}, {width_m + 0.05, -0.0, sill_m},
                   palette_.white_plastic, false, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  AddBoxToObject(frame_obj, frame, {-0.05, -0.03, sill_m + height_m},
                 {width_m + 0.05, 0, sill_m + height_m + 0.05}, palette_.white_plastic,
                 MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  AddBoxToObject(frame_obj, frame, {-0.05, -0.03, sill_m}, {0, 0, sill_m + height_m},
                 palette_.white_plastic, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  AddBoxToObject(frame_obj, frame, {width_m, -0.03, sill_m}, {width_m + 0.05, 0, sill_m + height_m},
                 palette_.white_plastic, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  const int glass =
      AddBoxObject(frame, "window_glass_" + std::to_string(model_.objects.size()), "window glass",
                   "window glass", {0, -0.012, sill_m}, {width_m, -0.01, sill_m + height_m},
                   palette_.glass, false, MeshBuilder::kMinY);
  model_.objects[glass].is_exclude = true;
  // A facade across the street, seen through the glass by a laser scanner: scan-only points
  // outside the room that crop_mask.npy marks as cropped.
  Rng rng(model_.objects.size(), 0x07ull);
  for (double x = -0.3; x <= width_m + 0.3; x += 0.03)
    for (double z = sill_m - 0.2; z <= sill_m + height_m + 0.3; z += 0.03) {
      model_.outside_points_room.push_back(
          frame * Vector3d(x + rng.Uniform(-0.01, 0.01), 2.5 + rng.Uniform(0, 0.05), z));
      const float shade = 0.45f + 0.2f * static_cast<float>(rng.Uniform());
      model_.outside_colors_rgb.push_back({shade, shade * 0.95f, shade * 0.85f});
    }
  return glass;
}

}  // namespace fungraph::synth
