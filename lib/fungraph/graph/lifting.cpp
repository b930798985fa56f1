#include "fungraph/graph/lifting.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace fungraph::graph {

const char* LiftOutcomeName(LiftOutcome outcome) {
  switch (outcome) {
    case LiftOutcome::kOk:
      return "ok";
    case LiftOutcome::kEmptyMask:
      return "empty mask";
    case LiftOutcome::kNoValidDepth:
      return "no valid depth";
    case LiftOutcome::kTooFewPoints:
      return "too few points";
  }
  return "?";
}

namespace {

// The whole pixels of `b`: pixel (c, r) covers [c - 0.5, c + 0.5); it is in the box when its
// centre is, i.e. x_min <= c < x_max. Empty when it holds no pixel; `b` is finite.
cv::Rect BoxPixels(const Box2d& b, int w, int h) {
  const int c0 = std::max(0, static_cast<int>(std::ceil(b.x_min)));
  const int r0 = std::max(0, static_cast<int>(std::ceil(b.y_min)));
  const int c1 = std::min(w, static_cast<int>(std::ceil(b.x_max)));
  const int r1 = std::min(h, static_cast<int>(std::ceil(b.y_max)));
  if (c1 <= c0 || r1 <= r0) return {};
  return {c0, r0, c1 - c0, r1 - r0};
}

// Depth at the frame's size: work on the box only (a hires frame has 2.8 M pixels and ~30
// detections), in one pass without a region mask; each point goes to `sink`. The pixels are those
// of a full-frame pass at this stride (rows and columns on the stride grid), and the camera is the
// region's that starts on that grid, so every point is the same double as DepthToWorldPoints
// gives on that region.
template <class Sink>
void ForEachBoxPointAtFrameSize(const cv::Mat& depth_m, const PinholeIntrinsics& intrinsics,
                                const Eigen::Isometry3d& world_from_cam, const cv::Rect& box,
                                const cv::Mat& source_mask, int stride, double max_depth_m,
                                Sink&& sink) {
  const int rc0 = box.x - box.x % stride, rr0 = box.y - box.y % stride;
  PinholeIntrinsics region_intrinsics = intrinsics;
  region_intrinsics.cx -= rc0;
  region_intrinsics.cy -= rr0;
  const auto first_on_grid = [stride](int from, int grid_origin) {
    return grid_origin + (from - grid_origin + stride - 1) / stride * stride;
  };
  const int c_begin = first_on_grid(box.x, rc0), r_begin = first_on_grid(box.y, rr0);
  // In float, as the Mat comparison of the other path (and of the code before) rounds it.
  const float max_depth = static_cast<float>(max_depth_m);
  for (int r = r_begin; r < box.y + box.height; r += stride) {
    const float* depth_row = depth_m.ptr<float>(r);
    const uint8_t* mask_row = source_mask.empty() ? nullptr : source_mask.ptr<uint8_t>(r);
    for (int c = c_begin; c < box.x + box.width; c += stride) {
      if (mask_row && mask_row[c] == 0) continue;
      const float d = depth_row[c];
      if (!(d > 0.f) || !std::isfinite(d) || d > max_depth) continue;
      sink(world_from_cam * BackProject(region_intrinsics, c - rc0, r - rr0, d));
    }
  }
}

// Depth at another resolution: bring the full-frame mask to it and scale the camera.
Points BoxPointsAtDepthSize(const cv::Mat& depth_m, const PinholeIntrinsics& intrinsics,
                            const Eigen::Isometry3d& world_from_cam, const cv::Rect& box,
                            const cv::Mat& source_mask, int stride, double max_depth_m) {
  const int w = intrinsics.width, h = intrinsics.height;
  cv::Mat mask(h, w, CV_8UC1, cv::Scalar(0));
  if (source_mask.empty())
    mask(box).setTo(255);
  else
    source_mask(box).copyTo(mask(box));
  cv::resize(mask, mask, depth_m.size(), 0, 0, cv::INTER_NEAREST);
  PinholeIntrinsics depth_intrinsics = intrinsics;
  depth_intrinsics.width = depth_m.cols;
  depth_intrinsics.height = depth_m.rows;
  const double sx = static_cast<double>(depth_m.cols) / w,
               sy = static_cast<double>(depth_m.rows) / h;
  depth_intrinsics.fx *= sx;
  depth_intrinsics.cx = (intrinsics.cx + 0.5) * sx - 0.5;
  depth_intrinsics.fy *= sy;
  depth_intrinsics.cy = (intrinsics.cy + 0.5) * sy - 0.5;
  // Too-far readings are masked out here; DepthToWorldPoints skips non-finite and <= 0 depth.
  mask.setTo(0, depth_m > max_depth_m);
  return DepthToWorldPoints(depth_m, depth_intrinsics, world_from_cam, mask, stride);
}

// The box's points, voxelised when voxel_m > 0 (objects); at the frame's size the voxels take
// the points as they are back-projected.
Points BoxPoints(const cv::Mat& depth_m, const PinholeIntrinsics& intrinsics,
                 const Eigen::Isometry3d& world_from_cam, const cv::Rect& box,
                 const cv::Mat& source_mask, int stride, double max_depth_m, double voxel_m) {
  if (depth_m.cols != intrinsics.width || depth_m.rows != intrinsics.height) {
    Points points = BoxPointsAtDepthSize(depth_m, intrinsics, world_from_cam, box, source_mask,
                                         stride, max_depth_m);
    return voxel_m > 0 ? VoxelDownsample(points, voxel_m) : points;
  }
  if (voxel_m > 0) {
    VoxelAccumulator voxels(voxel_m);
    ForEachBoxPointAtFrameSize(depth_m, intrinsics, world_from_cam, box, source_mask, stride,
                               max_depth_m, [&](const Eigen::Vector3d& p) { voxels.Add(p); });
    return voxels.Means();
  }
  Points points;
  ForEachBoxPointAtFrameSize(depth_m, intrinsics, world_from_cam, box, source_mask, stride,
                             max_depth_m, [&](const Eigen::Vector3d& p) { points.push_back(p); });
  return points;
}

}  // namespace

LiftResult LiftDetection(const Detection& detection, const cv::Mat& depth_m,
                         const PinholeIntrinsics& intrinsics,
                         const Eigen::Isometry3d& world_from_cam, const LiftingOptions& options,
                         const BoxSegmenter& segmenter) {
  LiftResult result;
  const int w = intrinsics.width, h = intrinsics.height;
  const Box2d& b = detection.box_px;
  if (!std::isfinite(b.x_min) || !std::isfinite(b.y_min) || !std::isfinite(b.x_max) ||
      !std::isfinite(b.y_max)) {
    result.outcome = LiftOutcome::kEmptyMask;
    return result;
  }
  const cv::Rect box_rect = BoxPixels(b, w, h);
  if (box_rect.empty() || depth_m.empty()) {
    result.outcome = depth_m.empty() ? LiftOutcome::kNoValidDepth : LiftOutcome::kEmptyMask;
    return result;
  }
  const bool is_object = detection.kind == DetectionKind::kObject;
  const int stride = is_object ? options.object_pixel_stride : options.element_pixel_stride;
  cv::Mat source_mask = detection.mask;
  if (source_mask.empty() && segmenter && options.segment_without_mask)
    source_mask = segmenter(detection, depth_m, w, h);
  if (!source_mask.empty() &&
      (source_mask.rows != h || source_mask.cols != w || source_mask.type() != CV_8UC1)) {
    result.outcome = LiftOutcome::kEmptyMask;  // a mask of another size cannot be placed
    return result;
  }
  if (!source_mask.empty() && cv::countNonZero(source_mask(box_rect)) == 0) {
    result.outcome = LiftOutcome::kEmptyMask;
    return result;
  }
  // Objects are voxelised before DBSCAN: same result on the surface, far fewer points to cluster.
  Points points = BoxPoints(depth_m, intrinsics, world_from_cam, box_rect, source_mask, stride,
                            options.max_depth_m, is_object ? options.object_voxel_m : 0.0);
  if (points.empty()) {
    result.outcome = LiftOutcome::kNoValidDepth;
    return result;
  }
  const double eps = is_object ? options.object_dbscan_eps_m : options.element_dbscan_eps_m;
  Points all_points = std::move(points);  // objects keep them: Segment::contact_points_m
  points = LargestCluster(all_points, eps, static_cast<size_t>(options.dbscan_min_points));
  if (!is_object) all_points.clear();
  if (points.size() < static_cast<size_t>(options.min_points)) {
    result.outcome = LiftOutcome::kTooFewPoints;
    return result;
  }
  Segment& s = result.segment;
  s.kind = detection.kind;
  s.label = detection.label;
  s.affordance = detection.affordance;
  s.score = detection.score;
  s.feature = detection.feature;
  s.box_px = detection.box_px;
  s.points_m = std::move(points);
  s.contact_points_m = std::move(all_points);
  return result;
}

std::optional<LiftResult> LiftMemo::Find(const std::string& frame_id, size_t detection_idx) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = results_.find({frame_id, detection_idx});
  if (it == results_.end()) return std::nullopt;
  ++hits_;
  return it->second;
}

void LiftMemo::Put(const std::string& frame_id, size_t detection_idx, const LiftResult& result) {
  std::lock_guard<std::mutex> lock(mutex_);
  results_.emplace(std::make_pair(frame_id, detection_idx), result);
}

size_t LiftMemo::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return results_.size();
}

size_t LiftMemo::hits() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hits_;
}

}  // namespace fungraph::graph
