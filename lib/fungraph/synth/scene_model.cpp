#include "fungraph/synth/scene_model.h"

#include <cmath>

namespace fungraph::synth {

uint16_t SceneModel::AddMaterial(const Material& m) {
  materials.push_back(m);
  return static_cast<uint16_t>(materials.size() - 1);
}

int SceneModel::AddObject(ObjectSpec spec) {
  objects.push_back(std::move(spec));
  return static_cast<int>(objects.size() - 1);
}

int SceneModel::AddElement(ElementSpec spec) {
  elements.push_back(std::move(spec));
  return static_cast<int>(elements.size() - 1);
}

uint16_t SceneModel::InstanceId(const Owner& owner) const {
  return static_cast<uint16_t>(1 + owner.idx + (owner.is_element ? objects.size() : 0));
}

void MeshBuilder::AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                              const Eigen::Vector3d& c) {
  Triangle t;
  t.a = room_from_local_ * a;
  t.b = room_from_local_ * b;
  t.c = room_from_local_ * c;
  t.owner = owner_;
  t.material_idx = material_;
  model_.triangles.push_back(t);
}

void MeshBuilder::AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  AddTriangle(a, b, c);
  AddTriangle(a, c, d);
}

void MeshBuilder::AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, unsigned faces) {
  const auto P = [&](int x, int y, int z) {
    return Eigen::Vector3d(x ? hi.x() : lo.x(), y ? hi.y() : lo.y(), z ? hi.z() : lo.z());
  };
  // Each quad is counter-clockwise seen from outside the box.
  if (faces & kMinX) AddQuad(P(0, 0, 0), P(0, 0, 1), P(0, 1, 1), P(0, 1, 0));
  if (faces & kMaxX) AddQuad(P(1, 0, 0), P(1, 1, 0), P(1, 1, 1), P(1, 0, 1));
  if (faces & kMinY) AddQuad(P(0, 0, 0), P(1, 0, 0), P(1, 0, 1), P(0, 0, 1));
  if (faces & kMaxY) AddQuad(P(0, 1, 0), P(0, 1, 1), P(1, 1, 1), P(1, 1, 0));
  if (faces & kMinZ) AddQuad(P(0, 0, 0), P(0, 1, 0), P(1, 1, 0), P(1, 0, 0));
  if (faces & kMaxZ) AddQuad(P(0, 0, 1), P(1, 0, 1), P(1, 1, 1), P(0, 1, 1));
}

void MeshBuilder::AddCylinder(const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                              double radius_m, double length_m, int segments, bool cap_base,
                              bool cap_top) {
  const Eigen::Vector3d w = axis.normalized();
  const Eigen::Vector3d helper =
      std::abs(w.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d u = w.cross(helper).normalized();
  const Eigen::Vector3d v = w.cross(u);
  const Eigen::Vector3d top = base + length_m * w;
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * M_PI * i / segments, a1 = 2 * M_PI * (i + 1) / segments;
    const Eigen::Vector3d r0 = radius_m * (std::cos(a0) * u + std::sin(a0) * v);
    const Eigen::Vector3d r1 = radius_m * (std::cos(a1) * u + std::sin(a1) * v);
    AddQuad(base + r0, base + r1, top + r1, top + r0);
    if (cap_top) AddTriangle(top, top + r0, top + r1);
    if (cap_base) AddTriangle(base, base + r1, base + r0);
  }
}

}  // namespace fungraph::synth
