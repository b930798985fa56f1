// The realistic presets: kitchen, bedroom, bathroom, office. Sizes follow common furniture
// standards (base cabinets 0.85-0.9 m high and 0.6 m deep, wall cabinets from 1.45 m, switches at
// 1.05-1.1 m, sockets at 0.3 m or above the counter at 1.1 m); the seed varies room size, order,
// counts, handle kinds and colours.
#include "fungraph/synth/rooms.h"

#include <algorithm>
#include <cmath>

#include "fungraph/synth/furniture.h"

namespace fungraph::synth {

namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Kit = FurnitureKit;
using Front = Kit::Front;
using Handle = Kit::Handle;

constexpr int kBar = static_cast<int>(Handle::kBar);
constexpr int kKnob = static_cast<int>(Handle::kKnob);

void SetWalk(SceneModel& m, double x, double y, double rx, double ry) {
  m.walk_center_m = {x, y};
  m.walk_radius_m = {std::max(0.15, rx), std::max(0.15, ry)};
}

// A free-standing pedal bin: cylinder body with a foot pedal at the front bottom.
int AddPedalBin(Kit& kit, const Isometry3d& frame, const std::string& name) {
  SceneModel& m = kit.model();
  const double r = 0.14, h = 0.42;
  const int obj = kit.AddBoxObject(
      frame, "trash_can_" + std::to_string(m.objects.size()), "trash can", name, {0.02, 0.02, 0.0},
      {2 * r - 0.02, 2 * r - 0.02, 0.01}, kit.palette().steel, false, MeshBuilder::kMaxZ);
  kit.AddCylinderToObject(obj, frame, {r, r, 0}, Vector3d::UnitZ(), r, h, kit.palette().steel);
  kit.AddCylinderToObject(obj, frame, {r, r, h}, Vector3d::UnitZ(), r + 0.005, 0.02,
                          kit.palette().black);
  kit.AddBoxElement(obj, frame, {r - 0.05, -0.05, 0.02}, {r + 0.05, 0.0, 0.04},
                    Affordance::kFootPush, "pedal", "lid", kit.palette().black, Vector3d::UnitZ());
  return obj;
}

// A desk or table lamp with a push switch on its base; returns the lamp object.
int AddLamp(Kit& kit, const Isometry3d& frame, const Vector3d& base_center,
            const std::string& name) {
  SceneModel& m = kit.model();
  const uint16_t shade = kit.VariedMaterial(0.92f, 0.86f, 0.70f, 0.06f, Pattern::kFabric, 0.005f);
  const int obj =
      kit.AddBoxObject(frame, "lamp_" + std::to_string(m.objects.size()), "lamp", name,
                       base_center + Vector3d(-0.07, -0.07, 0),
                       base_center + Vector3d(0.07, 0.07, 0.025), kit.palette().ceramic, false);
  kit.AddCylinderToObject(obj, frame, base_center + Vector3d(0, 0, 0.025), Vector3d::UnitZ(), 0.012,
                          0.28, kit.palette().metal);
  kit.AddCylinderToObject(obj, frame, base_center + Vector3d(0, 0, 0.25), Vector3d::UnitZ(), 0.12,
                          0.18, shade);
  kit.AddCylinderElement(obj, frame, base_center + Vector3d(0.045, -0.03, 0.025), Vector3d::UnitZ(),
                         0.01, 0.008, Affordance::kTipPush, "lamp switch", "lamp",
                         kit.palette().dark_plastic);
  return obj;
}

}  // namespace

void BuildKitchen(Kit& kit) {
  Rng& rng = kit.rng();
  SceneModel& m = kit.model();
  const double W = 3.7 + 0.5 * rng.Uniform(), D = 3.2 + 0.5 * rng.Uniform();
  const RoomShell& room = kit.AddRoom(W, D, 2.5 + 0.1 * rng.Uniform());
  const Palette& pal = kit.palette();
  const int handle = rng.Bernoulli(0.7) ? kBar : kKnob;
  const double base_d = 0.58, counter_z = 0.87;

  // Fridge-freezer at the left end of the cabinet run on wall 0.
  double x = 0.05;
  Kit::CabinetSpec fridge;
  fridge.object_id = "refrigerator_0";
  fridge.label = "refrigerator";
  fridge.name = "fridge";
  fridge.width_m = 0.7;
  fridge.depth_m = 0.65;
  fridge.height_m = 1.85;
  fridge.plinth_m = 0.03;
  fridge.body_material = pal.white_plastic;
  fridge.front_material = kit.Material(0.93f, 0.93f, 0.93f, Pattern::kMetal, 0.05f);
  fridge.handle_material = pal.steel;
  const bool freezer_bottom = rng.Bernoulli(0.6);
  Kit::FrontRow fridge_door{1.15, Front::kDoorLeftHinge, 1, kBar, "fridge door"};
  Kit::FrontRow freezer_door{0.6, Front::kDoorLeftHinge, 1, kBar, "freezer door"};
  if (freezer_bottom)
    fridge.rows = {fridge_door, freezer_door};
  else
    fridge.rows = {{0.55, Front::kDoorLeftHinge, 1, kBar, "freezer door"},
                   {1.2, Front::kDoorLeftHinge, 1, kBar, "fridge door"}};
  kit.AddCabinet(room.PieceFrame(0, x, fridge.depth_m), fridge);
  x += fridge.width_m + 0.02;
  const double run_start = x;

  // Base cabinets; the order of the drawer unit and the door unit varies.
  struct Unit {
    std::string kind;
    double width;
  };
  std::vector<Unit> units = {{"door", 0.6}, {"oven", 0.6}, {"drawers", 0.8}, {"sink", 0.8}};
  if (rng.Bernoulli(0.5)) std::swap(units[0], units[2]);
  int n_cab = 0;
  double sink_x = 0;
  for (const auto& u : units) {
    const Isometry3d frame = room.PieceFrame(0, x, base_d);
    if (u.kind == "oven") {
      // Oven: door with a bar handle and a control strip with two knobs.
      Kit::CabinetSpec oven;
      oven.object_id = "oven_0";
      oven.label = "oven";
      oven.name = "oven";
      oven.width_m = u.width;
      oven.depth_m = base_d;
      oven.height_m = 0.76;
      oven.body_material = pal.black;
      oven.front_material = kit.Material(0.15f, 0.15f, 0.16f, Pattern::kGlass, 0.3f);
      oven.handle_material = pal.steel;
      oven.rows = {{0.12, Front::kOpen, 1}, {0.55, Front::kDoorLeftHinge, 1, kBar, "oven door"}};
      oven.vertical_door_bar = false;
      const int oven_obj = kit.AddCabinet(frame, oven);
      // The oven door opens downwards about its bottom edge.
      ElementMotion& om = m.elements.back().motion;
      om.dir_room = frame.linear().col(0);
      om.origin_room = frame * Vector3d(0.5 * u.width, -0.01, 0.1);
      for (double kx : {0.42, 0.52})
        kit.AddKnob(oven_obj, frame, {kx * u.width / 0.6, 0, 0.70}, 0.017, 0.022,
                    Affordance::kRotate, "oven knob", "oven", pal.steel);
      // Stove: cooktop on the counter plus a front control strip with four burner knobs.
      const int stove = kit.AddBoxObject(frame, "stove_0", "stove", "stove", {0.01, 0.0, 0.76},
                                         {u.width - 0.01, 0.02, 0.86}, pal.black, true,
                                         MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
      kit.AddBoxToObject(stove, frame, {0.02, 0.03, counter_z + 0.04},
                         {u.width - 0.02, base_d - 0.03, counter_z + 0.046},
                         kit.Material(0.08f, 0.08f, 0.09f, Pattern::kGlass, 0.4f),
                         MeshBuilder::kMaxZ | MeshBuilder::kMinY);
      for (int b = 0; b < 4; ++b) {
        const double bx = (b % 2 ? 0.7 : 0.3) * u.width, by = b < 2 ? 0.17 : 0.4;
        kit.AddCylinderToObject(stove, frame, {bx, by, counter_z + 0.046}, Vector3d::UnitZ(),
                                b == 1 ? 0.1 : 0.075, 0.002, kit.Material(0.25f, 0.05f, 0.04f));
      }
      for (int k = 0; k < 4; ++k)
        kit.AddKnob(stove, frame, {(0.12 + 0.12 * k) * u.width / 0.6, 0, 0.81}, 0.016, 0.022,
                    Affordance::kRotate, "stove knob", "burner", pal.steel);
      m.tasks.push_back(
          {"Turn off all the burners of the stove",
           {static_cast<int>(m.elements.size()) - 4, static_cast<int>(m.elements.size()) - 3,
            static_cast<int>(m.elements.size()) - 2, static_cast<int>(m.elements.size()) - 1}});
    } else {
      Kit::CabinetSpec cab;
      cab.object_id = "cabinet_" + std::to_string(n_cab++);
      cab.width_m = u.width;
      cab.depth_m = base_d;
      cab.height_m = 0.86;
      cab.handle = static_cast<Handle>(handle);
      if (u.kind == "door") {
        cab.rows = {{0.16, Front::kDrawer, 1},
                    {0.6, rng.Bernoulli(0.5) ? Front::kDoorLeftHinge : Front::kDoorRightHinge, 1}};
      } else if (u.kind == "drawers") {
        cab.rows = {
            {0.18, Front::kDrawer, 1}, {0.26, Front::kDrawer, 1}, {0.34, Front::kDrawer, 1}};
      } else {
        sink_x = x;
        cab.rows = {{0.16, Front::kOpen, 1}, {0.6, Front::kDoorPair, 1}};
      }
      cab.name = u.kind == "sink"      ? "cabinet under the sink"
                 : u.kind == "drawers" ? "drawer unit"
                                       : "base cabinet next to the fridge";
      if (u.kind == "door" && x > run_start + 0.1) cab.name = "base cabinet next to the oven";
      if (u.kind == "drawers" && x <= run_start + 0.1) cab.name = "drawer unit next to the fridge";
      const int first_el = static_cast<int>(m.elements.size());
      kit.AddCabinet(frame, cab);
      if (u.kind == "sink")
        m.tasks.push_back({"Open the cabinet under the sink", {first_el, first_el + 1}});
    }
    x += u.width;
  }
  const double run_end = x;
  // Countertop over the base run (not over the fridge).
  const Isometry3d run_frame = room.PieceFrame(0, run_start, base_d);
  const int counter =
      kit.AddBoxObject(run_frame, "countertop_0", "countertop", "countertop", {0, -0.03, counter_z},
                       {run_end - run_start, base_d, counter_z + 0.04}, pal.countertop, false,
                       MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
  (void)counter;
  // Sink basin and tap on the counter above the sink cabinet.
  {
    const Isometry3d f = room.PieceFrame(0, sink_x, base_d);
    const int sink = kit.AddBoxObject(f, "sink_0", "sink", "sink", {0.1, 0.06, counter_z + 0.04},
                                      {0.7, 0.48, counter_z + 0.05}, pal.steel, true,
                                      MeshBuilder::kMaxZ | MeshBuilder::kMinY);
    kit.AddBoxToObject(sink, f, {0.15, 0.1, counter_z + 0.05}, {0.65, 0.44, counter_z + 0.051},
                       kit.Material(0.55f, 0.56f, 0.58f, Pattern::kMetal, 0.01f),
                       MeshBuilder::kMaxZ);
    kit.AddCylinderToObject(sink, f, {0.4, 0.52, counter_z + 0.04}, Vector3d::UnitZ(), 0.022, 0.24,
                            pal.steel);
    kit.AddCylinderToObject(sink, f, {0.4, 0.52, counter_z + 0.26}, -Vector3d::UnitY(), 0.012, 0.2,
                            pal.steel);
    kit.AddBoxElement(sink, f, {0.38, 0.47, counter_z + 0.29}, {0.42, 0.55, counter_z + 0.305},
                      Affordance::kRotate, "tap handle", "tap", pal.steel, Vector3d::UnitZ());
    m.elements.back().motion.type = "rot";
    m.elements.back().motion.dir_room = Vector3d::UnitZ();
  }
  // Wall cabinets above the base run (none above the stove).
  {
    int n_wall = 0;
    double wx = run_start;
    for (const auto& u : units) {
      if (u.kind != "oven") {
        Kit::CabinetSpec wc;
        wc.object_id = "wall_cabinet_" + std::to_string(n_wall++);
        wc.width_m = u.width;
        wc.depth_m = 0.34;
        wc.height_m = 0.7;
        wc.elevation_m = 1.45;
        wc.handle = static_cast<Handle>(handle);
        wc.rows = {{0.7, u.width > 0.7 ? Front::kDoorPair : Front::kDoorRightHinge, 1}};
        wc.name = u.kind == "sink"      ? "wall cabinet above the sink"
                  : u.kind == "drawers" ? "wall cabinet above the drawers"
                                        : "wall cabinet by the fridge";
        const int first_el = static_cast<int>(m.elements.size());
        kit.AddCabinet(room.PieceFrame(0, wx, wc.depth_m), wc);
        if (u.width > 0.7)
          m.tasks.push_back({"Open both doors of the " + wc.name, {first_el, first_el + 1}});
      } else {
        // Extractor hood above the stove.
        kit.AddBoxObject(room.PieceFrame(0, wx, 0.5), "hood_0", "hood", "extractor hood",
                         {0.02, 0, 1.6}, {u.width - 0.02, 0.5, 1.7}, pal.steel, false,
                         MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
      }
      wx += u.width;
    }
  }
  // A kettle on the counter, plugged into the socket above it; a free socket elsewhere.
  const double kettle_x = run_start + 0.25 + 0.1 * rng.Uniform();
  {
    const int kettle =
        kit.AddBoxObject(run_frame, "kettle_0", "kettle", "kettle",
                         {kettle_x - run_start - 0.09, 0.25, counter_z + 0.04},
                         {kettle_x - run_start + 0.09, 0.4, counter_z + 0.06}, pal.black, false);
    kit.AddCylinderToObject(kettle, run_frame, {kettle_x - run_start, 0.33, counter_z + 0.06},
                            Vector3d::UnitZ(), 0.075, 0.2, pal.white_plastic);
  }
  kit.AddSocket(0, kettle_x + 0.25, 1.1, true, "kettle");
  kit.AddSocket(0, std::min(run_end - 0.2, sink_x + 1.0), 1.1, false, "");
  // Door and light switch on wall 2, window on wall 1 or 3, bin near the sink.
  const double door_x = 0.3 + 0.6 * rng.Uniform() * (W - 1.6);
  kit.AddDoor(2, door_x, rng.Bernoulli(0.5));
  kit.AddLightSwitch(2, door_x + 1.05, 1.05);
  kit.AddSocket(2, door_x + 1.6, 0.3, false, "");
  const int window_wall = rng.Bernoulli(0.5) ? 1 : 3;
  kit.AddWindow(window_wall, 0.5 * (D - 1.2), 1.0, 1.2, 1.1);
  AddPedalBin(kit, room.PieceFrame(3, 0.4, 0.3), "trash bin");
  SetWalk(m, 0.5 * W, 0.55 * D, 0.5 * W - 1.15, 0.5 * D - 1.05);
}

void BuildBedroom(Kit& kit) {
  Rng& rng = kit.rng();
  SceneModel& m = kit.model();
  const double W = 3.6 + 0.5 * rng.Uniform(), D = 3.4 + 0.5 * rng.Uniform();
  const RoomShell& room = kit.AddRoom(W, D, 2.5);
  const Palette& pal = kit.palette();
  // Bed against wall 2 (centred), nightstands on both sides with lamps.
  const double bed_w = rng.Bernoulli(0.5) ? 1.6 : 1.4, bed_l = 2.05;
  const double bed_x = 0.5 * (W - bed_w) + rng.Uniform(-0.2, 0.2);
  const Isometry3d bed_frame = room.PieceFrame(2, bed_x, bed_l);
  const int bed = kit.AddBoxObject(bed_frame, "bed_0", "bed", "bed", {0, 0, 0}, {bed_w, bed_l, 0.3},
                                   pal.wood, true, MeshBuilder::kAllFaces & ~MeshBuilder::kMinZ);
  kit.AddBoxToObject(bed, bed_frame, {0.02, 0.02, 0.3}, {bed_w - 0.02, bed_l - 0.02, 0.52},
                     pal.fabric);
  kit.AddBoxToObject(bed, bed_frame, {0, bed_l - 0.06, 0.3}, {bed_w, bed_l, 1.05}, pal.wood);
  kit.AddBoxToObject(bed, bed_frame, {0.15, bed_l - 0.45, 0.52}, {bed_w - 0.15, bed_l - 0.1, 0.64},
                     pal.white_plastic);
  const char* sides[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    Kit::CabinetSpec ns;
    ns.object_id = "nightstand_" + std::to_string(s);
    ns.label = "cabinet";
    ns.name = std::string(sides[s]) + " nightstand";
    ns.width_m = 0.45;
    ns.depth_m = 0.4;
    ns.height_m = 0.55;
    ns.plinth_m = 0.05;
    ns.handle = Handle::kKnob;
    ns.rows = {{0.16, Front::kDrawer, 1},
               {0.3, rng.Bernoulli(0.5) ? Front::kDrawer : Front::kOpen, 1}};
    const double nx = s == 0 ? bed_x - 0.5 : bed_x + bed_w + 0.05;
    const Isometry3d f = room.PieceFrame(2, nx, ns.depth_m);
    kit.AddCabinet(f, ns);
    AddLamp(kit, f, {0.22, 0.2, 0.55}, "lamp on the " + ns.name);
  }
  // Lamp plugged into the socket by the left nightstand; both sockets clear of the nightstands
  // (the left nightstand spans bed_x - 0.5 .. bed_x - 0.05, the right one bed_x + bed_w + 0.05 ..
  // + 0.5), so a camera in the room can see them.
  kit.AddSocket(2, bed_x - 0.62, 0.3, true, "lamp");
  kit.AddSocket(2, bed_x + bed_w + 0.65, 0.3, false, "");
  // Dresser on wall 0 with 3 x 2 drawers (knobs).
  {
    Kit::CabinetSpec dr;
    dr.object_id = "dresser_0";
    dr.label = "cabinet";
    dr.name = "dresser";
    dr.width_m = 0.9 + 0.3 * rng.Uniform();
    dr.depth_m = 0.45;
    dr.height_m = 0.85;
    dr.handle = Handle::kKnob;
    dr.front_material = kit.VariedMaterial(0.85f, 0.82f, 0.76f, 0.08f, Pattern::kWood, 0.03f);
    const int cols = rng.Bernoulli(0.6) ? 2 : 1;
    dr.rows = {
        {0.2, Front::kDrawer, cols}, {0.24, Front::kDrawer, cols}, {0.3, Front::kDrawer, cols}};
    kit.AddCabinet(room.PieceFrame(0, 0.3 + 0.6 * rng.Uniform(), dr.depth_m), dr);
  }
  // Wardrobe on wall 1 or 3: a pair of doors with vertical bar handles and a bottom drawer.
  {
    Kit::CabinetSpec wd;
    wd.object_id = "wardrobe_0";
    wd.label = "cabinet";
    wd.name = "wardrobe";
    wd.width_m = 1.0;
    wd.depth_m = 0.6;
    wd.height_m = 2.0;
    wd.handle = Handle::kBar;
    wd.rows = {{1.6, Front::kDoorPair, 1}, {0.3, Front::kDrawer, 1}};
    const int first_el = static_cast<int>(m.elements.size());
    kit.AddCabinet(room.PieceFrame(1, 0.3, wd.depth_m), wd);
    m.tasks.push_back({"Open both doors of the wardrobe", {first_el, first_el + 1}});
  }
  const double door_x = W - 1.2;
  kit.AddDoor(0, door_x, true);
  kit.AddLightSwitch(0, door_x - 0.15, 1.05);
  kit.AddWindow(3, 0.5 * (D - 1.2), 0.9, 1.2, 1.2);
  SetWalk(m, 0.5 * W, 0.42 * D, 0.5 * W - 1.1, 0.1);
}

void BuildBathroom(Kit& kit) {
  Rng& rng = kit.rng();
  SceneModel& m = kit.model();
  const double W = 2.5 + 0.4 * rng.Uniform(), D = 2.3 + 0.4 * rng.Uniform();
  const RoomShell& room = kit.AddRoom(W, D, 2.4);
  const Palette& pal = kit.palette();
  // Tiled walls and floor.
  m.materials[pal.wall].pattern = Pattern::kTiles;
  m.materials[pal.wall].pattern_scale_m = 0.2f;
  m.materials[pal.floor] = Material{{0.5f, 0.5f, 0.52f}, Pattern::kTiles, 0.3f};
  // Toilet against wall 0 with a flush button on the cistern.
  {
    const double tx = 0.25 + 0.2 * rng.Uniform();
    const Isometry3d f = room.PieceFrame(0, tx, 0.65);
    const int toilet =
        kit.AddBoxObject(f, "toilet_0", "toilet", "toilet", {0.07, 0.2, 0}, {0.31, 0.55, 0.38},
                         pal.ceramic, true, MeshBuilder::kAllFaces & ~MeshBuilder::kMinZ);
    kit.AddBoxToObject(toilet, f, {0.02, 0.0, 0.38}, {0.36, 0.5, 0.42}, pal.ceramic);
    kit.AddBoxToObject(toilet, f, {0.0, 0.47, 0.42}, {0.38, 0.65, 0.8}, pal.ceramic,
                       MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
    kit.AddCylinderElement(toilet, f, {0.19, 0.56, 0.8}, Vector3d::UnitZ(), 0.028, 0.008,
                           Affordance::kTipPush, "flush button", "flush", pal.steel);
  }
  // Vanity with a basin, tap and a pair of doors with knobs; mirror cabinet above.
  const double vx = W - 1.1 - 0.2 * rng.Uniform();
  {
    Kit::CabinetSpec v;
    v.object_id = "vanity_0";
    v.name = "vanity";
    v.width_m = 0.8;
    v.depth_m = 0.46;
    v.height_m = 0.8;
    v.handle = Handle::kKnob;
    v.rows = {{0.8, Front::kDoorPair, 1}};
    const Isometry3d f = room.PieceFrame(0, vx, v.depth_m);
    const int first_el = static_cast<int>(m.elements.size());
    kit.AddCabinet(f, v);
    m.tasks.push_back({"Open the vanity under the sink", {first_el, first_el + 1}});
    const int sink =
        kit.AddBoxObject(f, "sink_0", "sink", "sink", {0.05, -0.02, 0.8}, {0.75, 0.46, 0.86},
                         pal.ceramic, true, MeshBuilder::kAllFaces & ~MeshBuilder::kMaxY);
    kit.AddBoxToObject(sink, f, {0.15, 0.06, 0.86}, {0.65, 0.36, 0.861},
                       kit.Material(0.8f, 0.82f, 0.85f), MeshBuilder::kMaxZ);
    kit.AddCylinderToObject(sink, f, {0.4, 0.41, 0.86}, Vector3d::UnitZ(), 0.018, 0.16, pal.steel);
    kit.AddCylinderToObject(sink, f, {0.4, 0.41, 1.0}, -Vector3d::UnitY(), 0.01, 0.12, pal.steel);
    kit.AddBoxElement(sink, f, {0.38, 0.37, 1.02}, {0.42, 0.45, 1.032}, Affordance::kRotate,
                      "tap handle", "tap", pal.steel, Vector3d::UnitZ());
    m.elements.back().motion.type = "rot";
    m.elements.back().motion.dir_room = Vector3d::UnitZ();
    // Mirror cabinet: one door whose front is a mirror (an exclude region) with a small knob.
    Kit::CabinetSpec mc;
    mc.object_id = "mirror_cabinet_0";
    mc.name = "mirror cabinet";
    mc.width_m = 0.6;
    mc.depth_m = 0.14;
    mc.height_m = 0.6;
    mc.elevation_m = 1.25;
    mc.handle = Handle::kKnob;
    mc.rows = {{0.6, Front::kDoorLeftHinge, 1, kKnob, "mirror door"}};
    const Isometry3d mf = room.PieceFrame(0, vx + 0.1, mc.depth_m);
    kit.AddCabinet(mf, mc);
    const int mirror = kit.AddBoxObject(mf, "mirror_0", "mirror", "mirror", {0.06, -0.021, 1.3},
                                        {0.46, -0.019, 1.8}, pal.glass, false, MeshBuilder::kMinY);
    m.objects[mirror].is_exclude = true;
    kit.AddSocket(1, D - 0.4, 1.2, true, "hair dryer");
  }
  // Bathtub along wall 2.
  kit.AddBoxObject(room.PieceFrame(2, 0.05, 0.72), "bathtub_0", "bathtub", "bathtub", {0, 0, 0},
                   {std::min(1.7, W - 0.1), 0.72, 0.55}, pal.ceramic, true,
                   MeshBuilder::kAllFaces & ~MeshBuilder::kMinZ & ~MeshBuilder::kMaxY);
  kit.AddDoor(3, 0.3, rng.Bernoulli(0.5));
  kit.AddLightSwitch(3, 1.35, 1.05);
  kit.AddWindow(1, 0.4, 1.4, 0.6, 0.6);
  SetWalk(m, 0.5 * W, 0.48 * D, 0.15, 0.15);
}

void BuildOffice(Kit& kit) {
  Rng& rng = kit.rng();
  SceneModel& m = kit.model();
  const double W = 3.4 + 0.5 * rng.Uniform(), D = 3.2 + 0.4 * rng.Uniform();
  const RoomShell& room = kit.AddRoom(W, D, 2.6);
  const Palette& pal = kit.palette();
  // Desk on wall 0: top on legs, a pedestal with three drawers (bar handles).
  const double desk_x = 0.4 + 0.4 * rng.Uniform(), desk_w = 1.4, desk_d = 0.7;
  const Isometry3d df = room.PieceFrame(0, desk_x, desk_d);
  const uint16_t desk_mat = kit.VariedMaterial(0.75f, 0.65f, 0.5f, 0.1f, Pattern::kWood, 0.05f);
  const int desk = kit.AddBoxObject(df, "desk_0", "table", "desk", {0, 0, 0.71},
                                    {desk_w, desk_d, 0.74}, desk_mat, true);
  for (double lx : {0.02, desk_w - 0.06})
    for (double ly : {0.04, desk_d - 0.08})
      kit.AddBoxToObject(desk, df, {lx, ly, 0}, {lx + 0.04, ly + 0.04, 0.71}, pal.metal,
                         MeshBuilder::kAllFaces & ~MeshBuilder::kMinZ & ~MeshBuilder::kMaxZ);
  {
    Kit::CabinetSpec ped;
    ped.object_id = "drawer_pedestal_0";
    ped.name = "drawer pedestal under the desk";
    ped.width_m = 0.42;
    ped.depth_m = 0.6;
    ped.height_m = 0.62;
    ped.plinth_m = 0.04;
    ped.against_wall = false;
    ped.handle = Handle::kBar;
    ped.rows = {{0.14, Front::kDrawer, 1}, {0.14, Front::kDrawer, 1}, {0.3, Front::kDrawer, 1}};
    kit.AddCabinet(room.PieceFrame(0, desk_x + desk_w - 0.5, 0.65), ped);
  }
  // Monitor, keyboard with a number pad, remote control.
  kit.AddBoxObject(df, "monitor_0", "tv_monitor", "monitor", {0.4, 0.5, 0.9}, {1.0, 0.53, 1.25},
                   pal.black, true);
  kit.AddBoxToObject(m.objects.size() - 1, df, {0.67, 0.53, 0.74}, {0.73, 0.58, 0.9}, pal.black);
  const int keyboard =
      kit.AddBoxObject(df, "keyboard_0", "keyboard", "keyboard", {0.48, 0.12, 0.74},
                       {0.92, 0.27, 0.76}, pal.dark_plastic, false);
  kit.AddBoxElement(keyboard, df, {0.82, 0.15, 0.76}, {0.9, 0.25, 0.766}, Affordance::kKeyPress,
                    "number pad", "keys", kit.Material(0.3f, 0.3f, 0.32f), Vector3d::UnitZ());
  const double rx = 0.15 + 0.15 * rng.Uniform();
  const int remote = kit.AddBoxObject(df, "remote_0", "remote", "remote control", {rx, 0.2, 0.74},
                                      {rx + 0.045, 0.36, 0.76}, pal.black, false);
  kit.AddCylinderElement(remote, df, {rx + 0.0225, 0.22, 0.76}, Vector3d::UnitZ(), 0.006, 0.004,
                         Affordance::kKeyPress, "remote power button", "power",
                         kit.Material(0.8f, 0.1f, 0.1f));
  AddLamp(kit, df, {desk_w - 0.2, 0.5, 0.74}, "desk lamp");
  // Chair in front of the desk.
  {
    const Isometry3d cf = room.PieceFrame(0, desk_x + 0.45, 1.2);
    const int chair = kit.AddBoxObject(cf, "chair_0", "chair", "office chair", {0, 0, 0.42},
                                       {0.5, 0.5, 0.48}, pal.fabric, true);
    kit.AddBoxToObject(chair, cf, {0.02, 0.0, 0.5}, {0.48, 0.06, 1.0}, pal.fabric);
    kit.AddCylinderToObject(chair, cf, {0.25, 0.25, 0.05}, Vector3d::UnitZ(), 0.03, 0.37,
                            pal.metal);
    kit.AddBoxToObject(chair, cf, {0.0, 0.22, 0.0}, {0.5, 0.28, 0.05}, pal.black);
  }
  // Shelf on wall 1 (open), filing cabinet on wall 3.
  {
    Kit::CabinetSpec sh;
    sh.object_id = "shelf_0";
    sh.label = "shelf";
    sh.name = "bookshelf";
    sh.width_m = 0.8;
    sh.depth_m = 0.35;
    sh.height_m = 1.8;
    sh.rows = {{0.45, Front::kOpen, 1},
               {0.45, Front::kOpen, 1},
               {0.45, Front::kOpen, 1},
               {0.4, Front::kDoorPair, 1}};
    sh.handle = Handle::kKnob;
    kit.AddCabinet(room.PieceFrame(1, 0.8, sh.depth_m), sh);
    Kit::CabinetSpec fc;
    fc.object_id = "filing_cabinet_0";
    fc.name = "filing cabinet";
    fc.width_m = 0.45;
    fc.depth_m = 0.6;
    fc.height_m = 1.0;
    fc.handle = Handle::kBar;
    fc.rows = {{0.32, Front::kDrawer, 1}, {0.32, Front::kDrawer, 1}, {0.3, Front::kDrawer, 1}};
    kit.AddCabinet(room.PieceFrame(3, 0.6, fc.depth_m), fc);
  }
  kit.AddSocket(0, desk_x + 0.25, 1.0, true, "monitor");  // above the desk top, not behind it
  kit.AddSocket(0, desk_x + desk_w + 0.4, 0.3, false, "");
  const double door_x = 0.4;
  kit.AddDoor(2, door_x, false);
  kit.AddLightSwitch(2, door_x + 1.05, 1.05);
  kit.AddThermostat(2, door_x + 1.05, 1.5);
  kit.AddWindow(3, D - 1.5, 0.9, 1.1, 1.2);
  AddPedalBin(kit, room.PieceFrame(0, desk_x - 0.35, 0.3), "waste bin");
  SetWalk(m, 0.5 * W, 0.55 * D, 0.5 * W - 1.2, 0.5 * D - 1.2);
}

}  // namespace fungraph::synth
