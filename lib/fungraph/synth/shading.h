#pragma once
// Surface colour shared by the laser scan (albedo with texture) and the renderer (albedo x
// lighting), so scan colours and frames agree like a real colourised scan and its photos.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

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
  x -= 6.2831853f * std::floor(x * kInvTwoPi + 0.5f);  // [-pi, pi)
  const float y = (4.0f / kPi) * x - (4.0f / (kPi * kPi)) * x * std::abs(x);
  return 0.225f * (y * std::abs(y) - y) + y;
}

// Albedo (RGB in [0, 1]) of a material at a room-frame point with surface normal n.
inline Eigen::Vector3f SurfaceAlbedo(const Material& m, const Eigen::Vector3f& p,
                                     const Eigen::Vector3f& n) {
  const float s = m.pattern_scale_m;
  float f = 1.0f;
  switch (m.pattern) {
    case Pattern::kPlain:
      break;
    case Pattern::kWood: {
      // Grain along the surface's longest in-plane axis: rings perturbed by a slow wave.
      const bool vertical = std::abs(n.z()) < 0.5f;
      const float a = vertical ? p.z() : p.x() + 0.37f * p.y();
      const float b = vertical ? p.x() + p.y() : p.y() - 0.37f * p.x();
      const float ring = FastSin((b + 0.02f * FastSin(a * 7.0f)) * (6.2832f / s * 0.2f) * 5.0f);
      f = 0.86f + 0.14f * ring * ring;
      break;
    }
    case Pattern::kTiles: {
      const float u = p.x() / s, v = (std::abs(n.z()) > 0.5f ? p.y() : p.z()) / s;
      const float gu = u - std::floor(u), gv = v - std::floor(v);
      const bool grout = gu < 0.04f || gv < 0.04f;
      f = grout ? 0.6f
                : 0.92f + 0.08f * Hash3(static_cast<int>(std::floor(u)),
                                        static_cast<int>(std::floor(v)), 7);
      break;
    }
    case Pattern::kPlaster: {
      const int qx = static_cast<int>(std::floor(p.x() / s)),
                qy = static_cast<int>(std::floor(p.y() / s)),
                qz = static_cast<int>(std::floor(p.z() / s));
      f = 0.94f + 0.06f * Hash3(qx, qy, qz);
      break;
    }
    case Pattern::kMetal:
      f = 0.9f + 0.1f * FastSin((p.x() + p.y() + p.z()) * (6.2832f / s));
      break;
    case Pattern::kGlass:
      // A soft sky gradient, brighter near the top.
      f = 0.85f + 0.25f * std::clamp(p.z() - 1.0f, 0.0f, 1.0f);
      break;
    case Pattern::kFabric: {
      const float w = FastSin(p.x() * (6.2832f / s)) * FastSin((p.y() + p.z()) * (6.2832f / s));
      f = 0.9f + 0.1f * w;
      break;
    }
  }
  return (m.albedo_rgb * f).cwiseMin(1.0f);
}

}  // namespace fungraph::synth
