#pragma once
// Laser-scan sampler: points over every scanned triangle on a jittered grid of the requested
// spacing (like a 5 mm voxel-downsampled Faro scan), coloured by the surface albedo. Each
// triangle draws from its own stream Rng(seed, triangle_idx), so the scan does not depend on the
// number of threads.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "fungraph/core/scene_types.h"
#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

struct ScanOptions {
  double spacing_m = 0.005;          // grid spacing on ordinary surfaces
  double element_spacing_m = 0.005;  // grid spacing on functional elements (never coarser)
  double noise_m = 0.001;            // range noise along the surface normal (1 sigma)
};

struct SampledScan {
  std::vector<Eigen::Vector3d> points_room;
  std::vector<Rgb8> colors_rgb;
  // Per point: the owner it was sampled on, or {false, UINT32_MAX} for outside points.
  std::vector<Owner> owners;
  size_t outside_begin = 0;  // points [outside_begin, size) lie outside the room (cropped)
};

SampledScan SampleScan(const SceneModel& model, const ScanOptions& options, uint64_t seed);

}  // namespace fungraph::synth
