#include "fungraph/synth/render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "fungraph/synth/shading.h"

namespace fungraph::synth {

namespace {

constexpr float kNearM = 0.02f;

struct ScreenVertex {
  float x, y, w;  // pixel coordinates and 1 / z
};

// Fills one screen-space triangle into the depth buffer (span per row). The buffer holds 1/z,
// which is affine in screen space, so the depth test needs no division per pixel.
void FillTriangle(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
                  int32_t tri_id, int width, int height, float* inv_depth, int32_t* ids) {
  // Edge functions E_i(x, y) = A x + B y + C, oriented so the interior is >= 0.
  const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (std::abs(area) < 1e-12f) return;
  const float sign = area > 0 ? 1.0f : -1.0f;
  const ScreenVertex* v[3] = {&a, &b, &c};
  float A[3], B[3], C[3];
  for (int i = 0; i < 3; ++i) {
    const ScreenVertex& p = *v[i];
    const ScreenVertex& q = *v[(i + 1) % 3];
    A[i] = sign * (p.y - q.y);
    B[i] = sign * (q.x - p.x);
    C[i] = sign * (p.x * q.y - p.y * q.x);
  }
  // 1/z is affine in screen space: w = wa x + wb y + wc.
  const double det = static_cast<double>(area);
  const double wa = ((b.w - a.w) * (c.y - a.y) - (c.w - a.w) * (b.y - a.y)) / det;
  const double wb = ((c.w - a.w) * (b.x - a.x) - (b.w - a.w) * (c.x - a.x)) / det;
  const double wc = a.w - wa * a.x - wb * a.y;
  const float min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
  const int y0 = std::max(0, static_cast<int>(std::ceil(min_y)));
  const int y1 = std::min(height - 1, static_cast<int>(std::floor(max_y)));
  for (int y = y0; y <= y1; ++y) {
    double xl = -1e30, xr = 1e30;
    bool empty = false;
    for (int i = 0; i < 3; ++i) {
      const double r = static_cast<double>(B[i]) * y + C[i];
      if (A[i] > 0)
        xl = std::max(xl, -r / A[i]);
      else if (A[i] < 0)
        xr = std::min(xr, -r / A[i]);
      else if (r < 0)
        empty = true;
    }
    if (empty) continue;
    const int x0 = std::max(0, static_cast<int>(std::ceil(xl - 1e-4)));
    const int x1 = std::min(width - 1, static_cast<int>(std::floor(xr + 1e-4)));
    if (x0 > x1) continue;
    float* wrow = inv_depth + static_cast<size_t>(y) * width;
    int32_t* idrow = ids + static_cast<size_t>(y) * width;
    double w = wa * x0 + wb * y + wc;
    for (int x = x0; x <= x1; ++x, w += wa) {
      const float wf = static_cast<float>(w);
      if (wf > wrow[x]) {  // closer; the buffer starts at 0, so w <= 0 never wins
        wrow[x] = wf;
        idrow[x] = tri_id;
      }
    }
  }
}

uint32_t PixelHash(uint64_t seed, uint32_t idx) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (idx + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return static_cast<uint32_t>(z ^ (z >> 31));
}

// What the shader needs of one frame and one row.
struct ShadeFrame {
  const RenderScene* scene;
  const RenderRequest* request;
  Eigen::Vector3f cam_pos;  // room frame
  Eigen::Vector3f step;     // ray direction change per pixel in x, room frame
  int width;
  float half_w, inv_diag2;
};
struct ShadeRow {
  int y;
  const int32_t* tri;
  const float* z;
  uint8_t* bgr;
  Eigen::Vector3f origin;  // ray direction (z = 1) at x = 0, room frame
  float dy2;               // squared distance to the image centre row
};

// Per-pixel values of one run, one array per quantity so each loop below is a plain float
// loop the compiler vectorises (the per-pixel struct-of-Eigen version was 2x slower).
struct ShadeScratch {
  std::vector<float> px, py, pz, factor, light, specular, noise;
  explicit ShadeScratch(int width)
      : px(width),
        py(width),
        pz(width),
        factor(width),
        light(width),
        specular(width),
        noise(width) {}
};

template <class Factor>
void FillFactor(const ShadeScratch& s, int n, float* out, Factor factor) {
  for (int i = 0; i < n; ++i) out[i] = factor(s.px[i], s.py[i], s.pz[i]);
}

// One run of pixels [x0, x0 + n) of a row, all on one triangle.
struct ShadeRunPixels {
  int x0, n;
  int32_t tri;
};

// The room-frame point seen at each pixel of the run, from its depth along the pixel's ray.
void BackProjectRun(const ShadeFrame& f, const ShadeRow& row, const ShadeRunPixels& run,
                    ShadeScratch& s) {
  const float* z = row.z + run.x0;
  float *px = s.px.data(), *py = s.py.data(), *pz = s.pz.data();
  const float cx = f.cam_pos.x(), cy = f.cam_pos.y(), cz = f.cam_pos.z();
  for (int i = 0; i < run.n; ++i) {
    const float xf = static_cast<float>(run.x0 + i);
    px[i] = cx + z[i] * (row.origin.x() + xf * f.step.x());
    py[i] = cy + z[i] * (row.origin.y() + xf * f.step.y());
    pz[i] = cz + z[i] * (row.origin.z() + xf * f.step.z());
  }
}

// The triangle's normal, turned towards the camera. A plane's points are all on one side of it
// as seen from the camera, so the run's first point decides for all.
Eigen::Vector3f NormalTowardsCamera(const ShadeFrame& f, const ShadeRunPixels& run,
                                    const ShadeScratch& s) {
  Eigen::Vector3f n = f.scene->normals[run.tri];
  if (n.dot(f.cam_pos - Eigen::Vector3f(s.px[0], s.py[0], s.pz[0])) < 0) n = -n;
  return n;
}

// The material's pattern brightness at each point (s.factor).
void FillPatternFactor(const Material& m, const Eigen::Vector3f& n, int n_px, ShadeScratch& s) {
  float* k = s.factor.data();
  const float sc = m.pattern_scale_m;
  switch (m.pattern) {
    case Pattern::kPlain:
      std::fill(k, k + n_px, 1.0f);
      break;
    case Pattern::kWood: {
      const bool vertical = WoodIsVertical(n);
      FillFactor(s, n_px, k,
                 [&](float x, float y, float zz) { return WoodFactor(x, y, zz, sc, vertical); });
      break;
    }
    case Pattern::kTiles: {
      const bool on_floor = TilesOnFloor(n);
      FillFactor(s, n_px, k,
                 [&](float x, float y, float zz) { return TilesFactor(x, y, zz, sc, on_floor); });
      break;
    }
    case Pattern::kPlaster:
      FillFactor(s, n_px, k,
                 [&](float x, float y, float zz) { return PlasterFactor(x, y, zz, sc); });
      break;
    case Pattern::kMetal:
      FillFactor(s, n_px, k, [&](float x, float y, float zz) { return MetalFactor(x, y, zz, sc); });
      break;
    case Pattern::kGlass:
      FillFactor(s, n_px, k, [](float, float, float zz) { return GlassFactor(zz); });
      break;
    case Pattern::kFabric:
      FillFactor(s, n_px, k,
                 [&](float x, float y, float zz) { return FabricFactor(x, y, zz, sc); });
      break;
  }
}

// Diffuse light at each point (s.light): an ambient term plus Lambert with distance falloff from
// the ceiling light, dimmed by lens vignetting towards the image corners.
void FillDiffuseLight(const ShadeFrame& f, const ShadeRow& row, const ShadeRunPixels& run,
                      const Eigen::Vector3f& n, ShadeScratch& s) {
  const Eigen::Vector3f& light_room = f.scene->light_room;
  const float lx = light_room.x(), ly = light_room.y(), lz = light_room.z();
  const float nx = n.x(), ny = n.y(), nz = n.z();
  const float *px = s.px.data(), *py = s.py.data(), *pz = s.pz.data();
  float* light = s.light.data();
  for (int i = 0; i < run.n; ++i) {
    const float tx = lx - px[i], ty = ly - py[i], tz = lz - pz[i];
    const float dist2 = std::max(0.05f, tx * tx + ty * ty + tz * tz);
    const float lambert = std::max(0.0f, (nx * tx + ny * ty + nz * tz) / std::sqrt(dist2));
    const float dx = static_cast<float>(run.x0 + i) - f.half_w;
    light[i] = (0.38f + 0.85f * lambert * std::min(1.0f, 2.5f / dist2)) *
               (1.0f - 0.22f * (dx * dx + row.dy2) * f.inv_diag2);  // lens vignetting
  }
}

// A Blinn-Phong highlight (s.specular) on metal and glass; zero on every other material.
void FillSpecular(const ShadeFrame& f, const Material& m, const Eigen::Vector3f& n, int n_px,
                  ShadeScratch& s) {
  float* specular = s.specular.data();
  if (m.pattern != Pattern::kMetal && m.pattern != Pattern::kGlass) {
    std::fill(specular, specular + n_px, 0.0f);
    return;
  }
  const Eigen::Vector3f& light_room = f.scene->light_room;
  const float lx = light_room.x(), ly = light_room.y(), lz = light_room.z();
  const float cx = f.cam_pos.x(), cy = f.cam_pos.y(), cz = f.cam_pos.z();
  const float nx = n.x(), ny = n.y(), nz = n.z();
  const float *px = s.px.data(), *py = s.py.data(), *pz = s.pz.data();
  for (int i = 0; i < n_px; ++i) {
    const float tx = lx - px[i], ty = ly - py[i], tz = lz - pz[i];
    const float vx = cx - px[i], vy = cy - py[i], vz = cz - pz[i];
    const float il = 1.0f / std::sqrt(tx * tx + ty * ty + tz * tz);
    const float iv = 1.0f / std::sqrt(vx * vx + vy * vy + vz * vz);
    const float hx = tx * il + vx * iv, hy = ty * il + vy * iv, hz = tz * il + vz * iv;
    const float c =
        std::max(0.0f, (nx * hx + ny * hy + nz * hz) / std::sqrt(hx * hx + hy * hy + hz * hz));
    const float c2 = c * c, c4 = c2 * c2, c8 = c4 * c4, c16 = c8 * c8, c32 = c16 * c16;
    specular[i] = 0.6f * c8 * c32;  // c^40
  }
}

// Sensor noise (s.noise) in 8-bit levels: the sum of two uniform bytes of the pixel's hash,
// centred, so each pixel's noise depends on the seed and its index only (not on threads).
void FillSensorNoise(const ShadeFrame& f, const ShadeRow& row, const ShadeRunPixels& run,
                     ShadeScratch& s) {
  const float noise_scale = f.request->sensor_noise / 147.0f;
  const uint32_t pixel0 = static_cast<uint32_t>(static_cast<size_t>(row.y) * f.width + run.x0);
  float* noise = s.noise.data();
  for (int i = 0; i < run.n; ++i) {
    const uint32_t h = PixelHash(f.request->noise_seed, pixel0 + static_cast<uint32_t>(i));
    noise[i] = noise_scale * static_cast<float>(static_cast<int>(h & 0xff) +
                                                static_cast<int>((h >> 8) & 0xff) - 255);
  }
}

// The run's BGR bytes: pattern x albedo (saturating at white) x diffuse light, plus highlight
// and noise, rounded and clamped to 8 bits.
void WriteRunColours(const Material& m, const ShadeRow& row, const ShadeRunPixels& run,
                     const ShadeScratch& s) {
  const float albedo[3] = {m.albedo_rgb[2], m.albedo_rgb[1], m.albedo_rgb[0]};  // BGR
  const float *k = s.factor.data(), *light = s.light.data();
  const float *specular = s.specular.data(), *noise = s.noise.data();
  uint8_t* out = row.bgr + 3 * run.x0;
  for (int i = 0; i < run.n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float value =
          255.0f * (std::min(1.0f, albedo[c] * k[i]) * light[i] + specular[i]) + noise[i];
      out[3 * i + c] = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
    }
  }
}

// Shades pixels [x0, x1) of one row, all on one triangle: pattern brightness x albedo, lit by
// Lambert + distance falloff from the ceiling light and an ambient term, a Blinn-Phong
// highlight on metal and glass, lens vignetting and sensor noise. Each stage fills one array of
// the scratch for the whole run.
void ShadeRun(const ShadeFrame& f, const ShadeRow& row, int x0, int x1, ShadeScratch& s) {
  const ShadeRunPixels run{x0, x1 - x0, row.tri[x0]};
  const Material& m = f.scene->materials[f.scene->material_idx[run.tri]];
  BackProjectRun(f, row, run, s);
  const Eigen::Vector3f n = NormalTowardsCamera(f, run, s);
  FillPatternFactor(m, n, run.n, s);
  FillDiffuseLight(f, row, run, n, s);
  FillSpecular(f, m, n, run.n, s);
  FillSensorNoise(f, row, run, s);
  WriteRunColours(m, row, run, s);
}

}  // namespace

RenderScene RenderScene::FromModel(const SceneModel& model) {
  RenderScene s;
  s.materials = model.materials;
  const size_t n = model.triangles.size();
  s.vertices.reserve(3 * n);
  s.normals.reserve(n);
  s.material_idx.reserve(n);
  s.instance_id.reserve(n);
  for (const Triangle& t : model.triangles) {
    s.vertices.push_back(t.a.cast<float>());
    s.vertices.push_back(t.b.cast<float>());
    s.vertices.push_back(t.c.cast<float>());
    Eigen::Vector3d nrm = (t.b - t.a).cross(t.c - t.a);
    s.normals.push_back(
        (nrm.norm() > 0 ? nrm.normalized() : Eigen::Vector3d::UnitZ()).cast<float>());
    s.material_idx.push_back(t.material_idx);
    s.instance_id.push_back(model.InstanceId(t.owner));
  }
  s.light_room = Eigen::Vector3f(static_cast<float>(0.5 * model.room_size_m.x()),
                                 static_cast<float>(0.5 * model.room_size_m.y()),
                                 static_cast<float>(model.room_size_m.z() - 0.05));
  return s;
}

namespace {

// Rasterises every triangle into buf.inv_depth (1 / z, 0 = empty) and buf.triangle_ids (-1 =
// empty), nearest surface first; triangles crossing the near plane are clipped.
void Rasterise(const RenderScene& scene, const PinholeIntrinsics& k,
               const Eigen::Isometry3d& cam_from_room, RenderBuffers& buf) {
  const int W = k.width, H = k.height;
  const size_t n_px = static_cast<size_t>(W) * H;
  buf.inv_depth.assign(n_px, 0.0f);
  buf.triangle_ids.assign(n_px, -1);
  const Eigen::Matrix3f R = cam_from_room.linear().cast<float>();
  const Eigen::Vector3f t = cam_from_room.translation().cast<float>();
  buf.cam_vertices.resize(scene.vertices.size());
  for (size_t i = 0; i < scene.vertices.size(); ++i)
    buf.cam_vertices[i] = R * scene.vertices[i] + t;
  const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  const auto project = [&](const Eigen::Vector3f& p) {
    return ScreenVertex{fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy, 1.0f / p.z()};
  };
  const size_t n_tri = scene.normals.size();
  for (size_t ti = 0; ti < n_tri; ++ti) {
    const Eigen::Vector3f* v = &buf.cam_vertices[3 * ti];
    const bool in0 = v[0].z() >= kNearM, in1 = v[1].z() >= kNearM, in2 = v[2].z() >= kNearM;
    if (!in0 && !in1 && !in2) continue;
    // Cheap frustum rejection: all vertices beyond one side of the image.
    if (in0 && in1 && in2) {
      const ScreenVertex a = project(v[0]), b = project(v[1]), c = project(v[2]);
      if ((a.x < -0.5f && b.x < -0.5f && c.x < -0.5f) ||
          (a.y < -0.5f && b.y < -0.5f && c.y < -0.5f) ||
          (a.x > W - 0.5f && b.x > W - 0.5f && c.x > W - 0.5f) ||
          (a.y > H - 0.5f && b.y > H - 0.5f && c.y > H - 0.5f))
        continue;
      FillTriangle(a, b, c, static_cast<int32_t>(ti), W, H, buf.inv_depth.data(),
                   buf.triangle_ids.data());
      continue;
    }
    // Clip against the near plane (Sutherland-Hodgman, one plane): at most 4 vertices.
    Eigen::Vector3f poly[4];
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3f& p = v[i];
      const Eigen::Vector3f& q = v[(i + 1) % 3];
      const bool pin = p.z() >= kNearM, qin = q.z() >= kNearM;
      if (pin) poly[n++] = p;
      if (pin != qin) {
        const float s = (kNearM - p.z()) / (q.z() - p.z());
        poly[n++] = p + s * (q - p);
      }
    }
    for (int i = 1; i + 1 < n; ++i)
      FillTriangle(project(poly[0]), project(poly[i]), project(poly[i + 1]),
                   static_cast<int32_t>(ti), W, H, buf.inv_depth.data(), buf.triangle_ids.data());
  }
}

// Depth, instance ids and shaded colour of every pixel from the rasterised buffers.
void ResolvePixels(const RenderScene& scene, const PinholeIntrinsics& k,
                   const Eigen::Isometry3d& cam_from_room, const RenderRequest& request,
                   const RenderBuffers& buf, RenderOutput& out) {
  const int W = k.width, H = k.height;
  const float fx = static_cast<float>(k.fx), fy = static_cast<float>(k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  out.depth_m.create(H, W, CV_32FC1);
  if (request.instance) out.instance.create(H, W, CV_16UC1);
  if (request.color) out.bgr.create(H, W, CV_8UC3);
  const Eigen::Isometry3f room_from_cam = cam_from_room.inverse().cast<float>();
  const Eigen::Matrix3f Rrc = room_from_cam.linear();
  const float inv_fx = 1.0f / fx, inv_fy = 1.0f / fy;
  ShadeFrame shade;
  shade.scene = &scene;
  shade.request = &request;
  shade.cam_pos = room_from_cam.translation();
  shade.step = Rrc.col(0) * inv_fx;
  shade.width = W;
  shade.half_w = 0.5f * W;
  shade.inv_diag2 = 4.0f / (static_cast<float>(W) * W + static_cast<float>(H) * H);
  // Shading is per pixel and independent: split rows across threads (nested inside the frame
  // loop, TBB balances both levels; results do not depend on the split).
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& rows) {
    ShadeScratch scratch(request.color ? W : 0);
    for (int y = rows.begin(); y < rows.end(); ++y) {
      const size_t row_start = static_cast<size_t>(y) * W;
      const int32_t* tri_row = buf.triangle_ids.data() + row_start;
      const float* w_row = buf.inv_depth.data() + row_start;
      float* drow = out.depth_m.ptr<float>(y);
      for (int x = 0; x < W; ++x) drow[x] = tri_row[x] < 0 ? 0.0f : 1.0f / w_row[x];
      if (request.instance) {
        uint16_t* irow = out.instance.ptr<uint16_t>(y);
        for (int x = 0; x < W; ++x) irow[x] = tri_row[x] < 0 ? 0 : scene.instance_id[tri_row[x]];
      }
      if (!request.color) continue;
      ShadeRow row;
      row.y = y;
      row.tri = tri_row;
      row.z = drow;
      row.bgr = out.bgr.ptr<uint8_t>(y);
      row.origin = Rrc * Eigen::Vector3f(-cx * inv_fx, (y - cy) * inv_fy, 1.0f);
      row.dy2 = (y - 0.5f * H) * (y - 0.5f * H);
      // Pixels of one triangle come in runs: the material, the pattern and the normal's side
      // are decided once per run.
      for (int x = 0; x < W;) {
        int end = x + 1;
        while (end < W && tri_row[end] == tri_row[x]) ++end;
        if (tri_row[x] < 0)
          std::fill(row.bgr + 3 * x, row.bgr + 3 * end, uint8_t{0});
        else
          ShadeRun(shade, row, x, end, scratch);
        x = end;
      }
    }
  });
}

}  // namespace

void RenderFrame(const RenderScene& scene, const PinholeIntrinsics& k,
                 const Eigen::Isometry3d& cam_from_room, const RenderRequest& request,
                 RenderBuffers& buf, RenderOutput& out) {
  Rasterise(scene, k, cam_from_room, buf);
  ResolvePixels(scene, k, cam_from_room, request, buf, out);
}

}  // namespace fungraph::synth
