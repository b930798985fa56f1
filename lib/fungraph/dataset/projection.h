#pragma once
// Projection of 3D point sets (SceneFun3D functional-element annotations, or any list of laser-scan
// vertex indices such as an object's points) into one posed RGB-D frame, with the depth-agreement
// occlusion test of FunGraph Sec. III-B.
//
// Per point (p_world = scan_points_world[index]):
//   1. p_cam = inverse(world_from_cam) * p_world; dropped when p_cam.z <= min_depth_m (behind the
//      camera or on its centre plane).
//   2. (u, v) = ProjectToPixel(intrinsics, p_cam); pixel (col, row) = (PixelIndex(u),
//   PixelIndex(v))
//      (pixel centres at integers, docs/conventions.md); dropped when outside the image.
//   3. The depth image is read at that pixel (scaled to the depth image's resolution when it
//   differs
//      from the intrinsics' size). The point is visible when the depth is valid (finite, > 0) and
//      |p_cam.z - depth_m| <= depth_tolerance_m. A pixel with invalid depth cannot confirm or
//      refute the point; by default it counts as NOT visible (invalid_depth_is_visible = false): a
//      label we cannot verify is not put into a training set. Set invalid_depth_is_visible to
//      accept it.
// Out-of-range indices (>= scan_points_world.size()) are counted in num_out_of_range and are not
// part of num_points (the denominator of visible_fraction).
//
// Box convention: the box is made of the PIXELS that hold at least one visible point. In the
// continuous Box2d convention (pixel (c, r) covers [c - 0.5, c + 0.5) x [r - 0.5, r + 0.5)):
//   box_px = [min_col - 0.5, max_col + 0.5) x [min_row - 0.5, max_row + 0.5)
// so box_px.area() = (max_col - min_col + 1) * (max_row - min_row + 1) pixels, and a single visible
// pixel gives a 1x1 box. In COCO/YOLO (pixel (c, r) covers [c, c + 1) x [r, r + 1)) the same box is
// CocoBboxFromBox(box_px) = [min_col, min_row, max_col - min_col + 1, max_row - min_row + 1].
// An empty result (no visible point) has an empty box_px (all zeros).
//
// An annotation is kept when box_px.area() >= MinBoxAreaPx2(options, width, height) (theta_area
// for the frame's image size, see below) AND visible_fraction = num_visible / num_points >=
// min_visible_fraction (and num_visible > 0).

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <span>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "fungraph/core/geometry.h"
#include "fungraph/core/options.h"
#include "fungraph/core/scene_types.h"

namespace fungraph::dataset {

struct ProjectionOptions {
  double depth_tolerance_m = 0.10;  // theta_depth: max |point depth - depth image| (m)
  // theta_area. The paper's 800 px^2 is for its 1920x1440 frames; by default
  // (min_box_area_px2 = -1) the threshold follows the frame size: min_box_area_px2_at_1920x1440 *
  // (W * H) / (1920 * 1440). A value >= 0 in min_box_area_px2 is an absolute px^2 threshold for
  // every frame size (and min_box_area_px2_at_1920x1440 is ignored). Use MinBoxAreaPx2().
  double min_box_area_px2 = -1;                // absolute theta_area (px^2), -1: scaled
  double min_box_area_px2_at_1920x1440 = 800;  // theta_area of a 1920x1440 frame (px^2)
  double min_visible_fraction = 0.6;           // theta_points: min fraction of the points visible
  double min_depth_m = 1e-6;                   // points with camera z <= this are behind the camera
  bool invalid_depth_is_visible = false;       // see the header comment (3.)

  static const OptionTable<ProjectionOptions>& Table();  // group "projection"
};

// What one point set looks like in one frame.
struct PointSetProjection {
  size_t num_points = 0;        // indices inside the scan (denominator of visible_fraction)
  size_t num_out_of_range = 0;  // indices >= scan size (not projected)
  size_t num_in_front = 0;      // z > min_depth_m
  size_t num_in_image = 0;      // in front and inside the image
  size_t num_visible = 0;       // inside the image and passing the depth test
  double visible_fraction = 0;  // num_visible / num_points (0 for an empty set)
  Box2d box_px;                 // pixels holding a visible point (convention above)
  // Distinct pixels (col, row) holding a visible point, sorted by (row, col). Filled only when
  // asked for (ProjectPointSet's `want_pixels`).
  std::vector<Eigen::Vector2i> visible_pixels;
};

// Projects scan_points_world[indices] into the frame. `depth_m` is CV_32FC1 metres (0 = invalid),
// of any size (lookups are scaled to it); an empty `depth_m` throws a kBadInput Error naming
// info.depth_path. Pure and thread-safe.
PointSetProjection ProjectPointSet(const std::vector<Eigen::Vector3d>& scan_points_world,
                                   std::span<const uint32_t> indices, const FrameInfo& info,
                                   const cv::Mat& depth_m, const ProjectionOptions& options,
                                   bool want_pixels = false);

// Reference frame size of min_box_area_px2_at_1920x1440 (SceneFun3D hires, the paper's).
inline constexpr int kReferenceFrameWidthPx = 1920;
inline constexpr int kReferenceFrameHeightPx = 1440;

// theta_area applied to a frame of width_px x height_px pixels: options.min_box_area_px2 when it
// is >= 0 (absolute), else options.min_box_area_px2_at_1920x1440 * (width_px * height_px) /
// (1920 * 1440). Portrait 1440x1920 frames have the same area as landscape ones. The ONE place
// that resolves theta_area: the dataset projection, its statistics and the oracle detector use it.
double MinBoxAreaPx2(const ProjectionOptions& options, int width_px, int height_px);

// Whether a projection passes the area and visibility thresholds in a frame of width_px x
// height_px pixels (MinBoxAreaPx2).
bool PassesThresholds(const PointSetProjection& p, const ProjectionOptions& options, int width_px,
                      int height_px);

// Logs (info) theta_area for a frame size the first time this process sees that size with these
// options; later calls with the same (options, size) are silent. Thread-safe. `who` names the
// stage ("fungraph-dataset", "oracle").
void LogMinBoxAreaOnce(const ProjectionOptions& options, int width_px, int height_px,
                       const std::string& who);

struct ProjectedAnnotation {
  size_t annotation_idx = 0;  // position in SceneAnnotations::annotations
  // The annotation's label; kExclude when it has none (2024 pre-release JSON) or is `exclude`.
  Affordance label = Affordance::kExclude;
  bool has_label = false;
  Box2d box_px;
  size_t num_points = 0;
  size_t num_visible = 0;
  size_t num_out_of_range = 0;
  double visible_fraction = 0;
  std::vector<Eigen::Vector2i> visible_pixels;  // only with want_pixels
  bool kept = false;  // PassesThresholds (class filtering is the dataset builder's job)
};

// Projects every annotation of a scene into one frame. Returns one entry per annotation with at
// least one visible point, in annotation order (annotation_idx says which). Annotations labelled
// `exclude` are projected too (kept may be true): callers decide which labels are classes.
std::vector<ProjectedAnnotation> ProjectAnnotations(
    const std::vector<Eigen::Vector3d>& scan_points_world, const SceneAnnotations& annotations,
    const FrameInfo& info, const cv::Mat& depth_m, const ProjectionOptions& options,
    bool want_pixels = false);

// COCO [x, y, w, h] (pixel (c, r) covers [c, c + 1)) of a Box2d in fungraph's convention
// (pixel centres at integers): shifts by +0.5.
std::array<double, 4> CocoBboxFromBox(const Box2d& box_px);
// Inverse of CocoBboxFromBox.
Box2d BoxFromCocoBbox(const std::array<double, 4>& xywh);

}  // namespace fungraph::dataset
