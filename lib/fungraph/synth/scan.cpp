#include "fungraph/synth/scan.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "fungraph/core/random.h"
#include "fungraph/synth/shading.h"

namespace fungraph::synth {

namespace {

Rgb8 ToRgb8(const Eigen::Vector3f& c) {
  const auto q = [](float v) {
    return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
  };
  return {q(c.x()), q(c.y()), q(c.z())};
}

// Jittered grid over one triangle in its own plane: u along edge ab, v = n x u.
void SampleTriangle(const Triangle& t, const Material& material, double spacing_m, double noise_m,
                    Rng& rng, std::vector<Eigen::Vector3d>& points, std::vector<Rgb8>& colors) {
  const Eigen::Vector3d ab = t.b - t.a, ac = t.c - t.a;
  const Eigen::Vector3d normal_raw = ab.cross(ac);
  const double area2 = normal_raw.norm();
  const double len_ab = ab.norm();
  if (area2 <= 1e-14 || len_ab <= 1e-9) return;
  const Eigen::Vector3d n = normal_raw / area2;
  const Eigen::Vector3d u = ab / len_ab;
  const Eigen::Vector3d v = n.cross(u);
  const double cu = ac.dot(u), cv = ac.dot(v);  // cv > 0
  const double u_lo = std::min(0.0, cu), u_hi = std::max(len_ab, cu);
  const double s = spacing_m;
  const double phase_u = rng.Uniform(0, s), phase_v = rng.Uniform(0, s);
  // Barycentric test in the plane: p = a + alpha * ab + beta * ac.
  const double inv_det = 1.0 / (len_ab * cv);
  const Eigen::Vector3f nf = n.cast<float>();
  for (double y = phase_v; y < cv; y += s) {
    for (double x = u_lo + phase_u; x < u_hi; x += s) {
      const double px = x + rng.Uniform(-0.3, 0.3) * s, py = y + rng.Uniform(-0.3, 0.3) * s;
      const double beta = py * len_ab * inv_det;
      const double alpha = (px * cv - py * cu) * inv_det;
      if (alpha < 0 || beta < 0 || alpha + beta > 1) continue;
      const Eigen::Vector3d p = t.a + alpha * ab + beta * ac + rng.Normal(0, noise_m) * n;
      points.push_back(p);
      colors.push_back(ToRgb8(SurfaceAlbedo(material, p.cast<float>(), nf)));
    }
  }
}

}  // namespace

SampledScan SampleScan(const SceneModel& model, const ScanOptions& options, uint64_t seed) {
  const size_t n_tri = model.triangles.size();
  std::vector<std::vector<Eigen::Vector3d>> pts(n_tri);
  std::vector<std::vector<Rgb8>> cols(n_tri);
  tbb::parallel_for(size_t{0}, n_tri, [&](size_t i) {
    const Triangle& t = model.triangles[i];
    if (!t.scanned) return;
    Rng rng(seed, i);
    const double spacing = t.owner.is_element
                               ? std::min(options.spacing_m, options.element_spacing_m)
                               : options.spacing_m;
    SampleTriangle(t, model.materials[t.material_idx], spacing, options.noise_m, rng, pts[i],
                   cols[i]);
  });
  SampledScan out;
  size_t total = model.outside_points_room.size();
  for (const auto& p : pts) total += p.size();
  out.points_room.reserve(total);
  out.colors_rgb.reserve(total);
  out.owners.reserve(total);
  for (size_t i = 0; i < n_tri; ++i) {
    out.points_room.insert(out.points_room.end(), pts[i].begin(), pts[i].end());
    out.colors_rgb.insert(out.colors_rgb.end(), cols[i].begin(), cols[i].end());
    out.owners.insert(out.owners.end(), pts[i].size(), model.triangles[i].owner);
  }
  out.outside_begin = out.points_room.size();
  for (size_t i = 0; i < model.outside_points_room.size(); ++i) {
    out.points_room.push_back(model.outside_points_room[i]);
    out.colors_rgb.push_back(ToRgb8(model.outside_colors_rgb[i]));
    out.owners.push_back(Owner{false, UINT32_MAX});
  }
  return out;
}

}  // namespace fungraph::synth
