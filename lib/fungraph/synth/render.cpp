#include "fungraph/synth/render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "fungraph/synth/shading.h"

namespace fungraph::synth {

namespace {

constexpr float kNearM = 0.02f;

struct ScreenVertex {
  float x, y, w;  // pixel coordinates and 1 / z
};

// Fills one screen-space triangle into the z-buffer (span per row).
void FillTriangle(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c,
                  int32_t tri_id, int width, int height, float* zbuf, int32_t* ids) {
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
    float* zrow = zbuf + static_cast<size_t>(y) * width;
    int32_t* idrow = ids + static_cast<size_t>(y) * width;
    double w = wa * x0 + wb * y + wc;
    for (int x = x0; x <= x1; ++x, w += wa) {
      if (w <= 0) continue;
      const float z = static_cast<float>(1.0 / w);
      if (z < zrow[x]) {
        zrow[x] = z;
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

void RenderFrame(const RenderScene& scene, const PinholeIntrinsics& k,
                 const Eigen::Isometry3d& cam_from_room, const RenderRequest& request,
                 RenderBuffers& buf, RenderOutput& out) {
  const int W = k.width, H = k.height;
  const size_t n_px = static_cast<size_t>(W) * H;
  buf.z_buffer.assign(n_px, std::numeric_limits<float>::infinity());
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
      FillTriangle(a, b, c, static_cast<int32_t>(ti), W, H, buf.z_buffer.data(),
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
                   static_cast<int32_t>(ti), W, H, buf.z_buffer.data(), buf.triangle_ids.data());
  }

  out.depth_m.create(H, W, CV_32FC1);
  if (request.instance) out.instance.create(H, W, CV_16UC1);
  if (request.color) out.bgr.create(H, W, CV_8UC3);
  const Eigen::Isometry3f room_from_cam = cam_from_room.inverse().cast<float>();
  const Eigen::Matrix3f Rrc = room_from_cam.linear();
  const Eigen::Vector3f cam_pos = room_from_cam.translation();
  const float inv_fx = 1.0f / fx, inv_fy = 1.0f / fy;
  const float inv_diag2 = 4.0f / (static_cast<float>(W) * W + static_cast<float>(H) * H);
  // Ray direction in the room frame, per pixel: row_origin + x * step (no matrix per pixel).
  const Eigen::Vector3f step = Rrc.col(0) * inv_fx;
  // Shading is per pixel and independent: split rows across threads (nested inside the frame
  // loop, TBB balances both levels; results do not depend on the split).
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 16), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y < rows.end(); ++y) {
      float* drow = out.depth_m.ptr<float>(y);
      uint16_t* irow = request.instance ? out.instance.ptr<uint16_t>(y) : nullptr;
      uint8_t* crow = request.color ? out.bgr.ptr<uint8_t>(y) : nullptr;
      const Eigen::Vector3f row_origin =
          Rrc * Eigen::Vector3f(-cx * inv_fx, (y - cy) * inv_fy, 1.0f);
      const float dy2 = (y - 0.5f * H) * (y - 0.5f * H);
      for (int x = 0; x < W; ++x) {
        const size_t i = static_cast<size_t>(y) * W + x;
        const int32_t tri = buf.triangle_ids[i];
        if (tri < 0) {
          drow[x] = 0;
          if (irow) irow[x] = 0;
          if (crow) crow[3 * x] = crow[3 * x + 1] = crow[3 * x + 2] = 0;
          continue;
        }
        const float z = buf.z_buffer[i];
        drow[x] = z;
        if (irow) irow[x] = scene.instance_id[tri];
        if (!crow) continue;
        const Eigen::Vector3f p_room = cam_pos + z * (row_origin + static_cast<float>(x) * step);
        Eigen::Vector3f n = scene.normals[tri];
        const Eigen::Vector3f to_cam = cam_pos - p_room;
        if (n.dot(to_cam) < 0) n = -n;
        const Material& m = scene.materials[scene.material_idx[tri]];
        const Eigen::Vector3f albedo = SurfaceAlbedo(m, p_room, n);
        const Eigen::Vector3f to_light = scene.light_room - p_room;
        const float dist2 = std::max(0.05f, to_light.squaredNorm());
        const float lambert = std::max(0.0f, n.dot(to_light) / std::sqrt(dist2));
        float light = 0.38f + 0.85f * lambert * std::min(1.0f, 2.5f / dist2);
        float specular = 0;
        if (m.pattern == Pattern::kMetal || m.pattern == Pattern::kGlass) {
          const Eigen::Vector3f h = (to_light.normalized() + to_cam.normalized()).normalized();
          float c = std::max(0.0f, n.dot(h));  // c^40 by squaring: c^8 * c^32
          const float c2 = c * c, c4 = c2 * c2, c8 = c4 * c4, c16 = c8 * c8, c32 = c16 * c16;
          c = c8 * c32;
          specular = 0.6f * c;
        }
        const float r2 = ((x - 0.5f * W) * (x - 0.5f * W) + dy2) * inv_diag2;
        light *= 1.0f - 0.22f * r2;  // lens vignetting
        const uint32_t h = PixelHash(request.noise_seed, static_cast<uint32_t>(i));
        const float noise =
            request.sensor_noise * ((h & 0xff) + ((h >> 8) & 0xff) - 255.0f) / 147.0f;
        for (int c = 0; c < 3; ++c) {
          const float value = 255.0f * (albedo[2 - c] * light + specular) + noise;
          crow[3 * x + c] = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
        }
      }
    }
  });
}

}  // namespace fungraph::synth
