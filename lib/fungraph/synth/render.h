#pragma once
// Z-buffer triangle rasteriser for synthetic frames: exact depth (z along the optical axis,
// metres), an instance-id image and a shaded, textured colour image. Triangles are clipped at the
// near plane and filled span by span (per row, the x range where all three edge functions are
// non-negative), so cost grows with covered pixels, not with bounding boxes. One call renders
// one frame on the calling thread; callers parallelise over frames.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "fungraph/core/camera.h"
#include "fungraph/synth/scene_model.h"

namespace fungraph::synth {

// The model's triangles in float, with per-triangle data the shader needs.
struct RenderScene {
  std::vector<Eigen::Vector3f> vertices;  // 3 per triangle, room frame
  std::vector<Eigen::Vector3f> normals;   // 1 per triangle, unit
  std::vector<uint16_t> material_idx;
  std::vector<uint16_t> instance_id;  // SceneModel::InstanceId of the owner
  std::vector<Material> materials;
  Eigen::Vector3f light_room{1.5f, 1.5f, 2.4f};  // ceiling light

  static RenderScene FromModel(const SceneModel& model);
};

struct RenderOutput {
  cv::Mat bgr;       // CV_8UC3 (when colour requested)
  cv::Mat depth_m;   // CV_32FC1, 0 where nothing was hit
  cv::Mat instance;  // CV_16UC1, 0 = background
};

struct RenderRequest {
  bool color = true;
  bool instance = true;
  uint64_t noise_seed = 0;    // sensor noise in the colour image (deterministic per frame)
  float sensor_noise = 1.5f;  // 1 sigma, in 8-bit levels
};

// Reusable per-thread buffers, so rendering many frames does not reallocate.
struct RenderBuffers {
  std::vector<float> inv_depth;  // 1 / z per pixel, 0 = nothing hit
  std::vector<int32_t> triangle_ids;
  std::vector<Eigen::Vector3f> cam_vertices;
};

void RenderFrame(const RenderScene& scene, const PinholeIntrinsics& intrinsics,
                 const Eigen::Isometry3d& cam_from_room, const RenderRequest& request,
                 RenderBuffers& buffers, RenderOutput& out);

}  // namespace fungraph::synth
