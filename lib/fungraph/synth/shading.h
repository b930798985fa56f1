#pragma once
// Surface colour shared by the laser scan (albedo with texture) and the renderer (albedo x
// lighting), so scan colours and frames agree like a real colourised scan and its photos.
// Each pattern is its own small function so the renderer can pick it once per run of pixels
// on one triangle instead of once per pixel.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

// floor() for |x| < 2^31 without a libm call (baseline x86-64 has no SSE4.1 round).
inline float FastFloor(float x) {
  const float t = static_cast<float>(static_cast<int32_t>(x));
  return t - (x < t ? 1.0f : 0.0f);
}
inline int FastFloorInt(float x) {
  const int32_t t = static_cast<int32_t>(x);
  return t - (x < static_cast<float>(t) ? 1 : 0);
}

// Integer hash of a lattice cell, in [0, 1).
inline float Hash3(int x, int y, int z) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8da6b343u ^ static_cast<uint32_t>(y) * 0xd8163841u ^
               static_cast<uint32_t>(z) * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<float>(h & 0xffffffu) * (1.0f / 16777216.0f);
}

// sin(x) to about 1e-3, several times cheaper than std::sin: textures only need the shape.
inline float FastSin(float x) {  // NOLINT
  constexpr float kInvTwoPi = 0.15915494f, kPi = 3.14159265f;
  x -= 6.2831853f * FastFloor(x * kInvTwoPi + 0.5f);  // [-pi, pi)
  const float y = (4.0f / kPi) * x - (4.0f / (kPi * kPi)) * x * std::abs(x);
  return 0.225f * (y * std::abs(y) - y) + y;
}

// Brightness factors of the patterns at room-frame point (x, y, z) (s = pattern_scale_m).
// Plain floats, so the renderer's per-run loops over them vectorise.
// Wood grain runs along the surface's longest in-plane axis: rings perturbed by a slow wave.
inline bool WoodIsVertical(const Eigen::Vector3f& n) { return std::abs(n.z()) < 0.5f; }
inline float WoodFactor(float x, float y, float z, float s, bool vertical) {
  const float a = vertical ? z : x + 0.37f * y;
  const float b = vertical ? x + y : y - 0.37f * x;
  const float ring = FastSin((b + 0.02f * FastSin(a * 7.0f)) * (6.2832f / s * 0.2f) * 5.0f);
  return 0.86f + 0.14f * ring * ring;
}
inline bool TilesOnFloor(const Eigen::Vector3f& n) { return std::abs(n.z()) > 0.5f; }
inline float TilesFactor(float x, float y, float z, float s, bool on_floor) {
  const float u = x / s, v = (on_floor ? y : z) / s;
  const float fu = FastFloor(u), fv = FastFloor(v);
  const bool grout = u - fu < 0.04f || v - fv < 0.04f;
  return grout ? 0.6f : 0.92f + 0.08f * Hash3(static_cast<int>(fu), static_cast<int>(fv), 7);
}
inline float PlasterFactor(float x, float y, float z, float s) {
  return 0.94f + 0.06f * Hash3(FastFloorInt(x / s), FastFloorInt(y / s), FastFloorInt(z / s));
}
inline float MetalFactor(float x, float y, float z, float s) {
  return 0.9f + 0.1f * FastSin((x + y + z) * (6.2832f / s));
}
// A soft sky gradient, brighter near the top.
inline float GlassFactor(float z) { return 0.85f + 0.25f * std::clamp(z - 1.0f, 0.0f, 1.0f); }
inline float FabricFactor(float x, float y, float z, float s) {
  return 0.9f + 0.1f * FastSin(x * (6.2832f / s)) * FastSin((y + z) * (6.2832f / s));
}

inline float PatternFactor(const Material& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const float s = m.pattern_scale_m, x = p.x(), y = p.y(), z = p.z();
  switch (m.pattern) {
    case Pattern::kPlain:
      return 1.0f;
    case Pattern::kWood:
      return WoodFactor(x, y, z, s, WoodIsVertical(n));
    case Pattern::kTiles:
      return TilesFactor(x, y, z, s, TilesOnFloor(n));
    case Pattern::kPlaster:
      return PlasterFactor(x, y, z, s);
    case Pattern::kMetal:
      return MetalFactor(x, y, z, s);
    case Pattern::kGlass:
      return GlassFactor(z);
    case Pattern::kFabric:
      return FabricFactor(x, y, z, s);
  }
  return 1.0f;
}

// Albedo (RGB in [0, 1]) of a material at a room-frame point with surface normal n.
inline Eigen::Vector3f SurfaceAlbedo(const Material& m, const Eigen::Vector3f& p,
                                     const Eigen::Vector3f& n) {
  return (m.albedo_rgb * PatternFactor(m, p, n)).cwiseMin(1.0f);
}

}  // namespace fungraph::synth
