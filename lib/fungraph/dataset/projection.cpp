#include "fungraph/dataset/projection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <tuple>

#include "fungraph/core/camera.h"
#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"

namespace fungraph::dataset {

const OptionTable<ProjectionOptions>& ProjectionOptions::Table() {
  static const OptionTable<ProjectionOptions> t(
      "projection",
      {Opt("depth_tolerance_m", &ProjectionOptions::depth_tolerance_m, "m",
           "theta_depth: max |point depth - depth image| for a visible point", InRange(0.0, 10.0)),
       Opt("min_box_area_px2", &ProjectionOptions::min_box_area_px2, "px^2",
           "theta_area as an absolute value for every frame size; -1: scaled from "
           "min_box_area_px2_at_1920x1440 by the frame area",
           [](const nlohmann::json& v) -> std::string {
             return v.is_number() && ((v.get<double>() >= 0 && v.get<double>() <= 1e8) ||
                                      v.get<double>() == -1)
                        ? ""
                        : "must be in [0, 1e+08] (absolute px^2) or -1 (scaled from "
                          "min_box_area_px2_at_1920x1440)";
           }),
       Opt("min_box_area_px2_at_1920x1440", &ProjectionOptions::min_box_area_px2_at_1920x1440,
           "px^2",
           "theta_area of a 1920x1440 frame (the paper's 800), scaled by W*H/(1920*1440) for a "
           "W x H frame when min_box_area_px2 is -1",
           InRange(0.0, 1e8)),
       Opt("min_visible_fraction", &ProjectionOptions::min_visible_fraction, "",
           "theta_points: min fraction of the annotation's points that are visible",
           InRange(0.0, 1.0)),
       Opt("min_depth_m", &ProjectionOptions::min_depth_m, "m",
           "points with camera z <= this are behind the camera",
           AllOf({GreaterThan(0.0), InRange(0.0, 10.0)})),
       Opt("invalid_depth_is_visible", &ProjectionOptions::invalid_depth_is_visible, "",
           "count a point whose depth pixel is invalid (0) as visible (default: not visible)")});
  return t;
}

namespace {

// Per-frame constants, hoisted out of the point loop.
struct FrameProjector {
  Eigen::Matrix3d rotation;  // cam_from_world
  Eigen::Vector3d translation;
  PinholeIntrinsics k;
  const cv::Mat* depth;
  bool same_size;
  double sx, sy;  // depth pixels per image pixel
  double tol, min_z;
  bool invalid_visible;

  FrameProjector(const FrameInfo& info, const cv::Mat& depth_m, const ProjectionOptions& o)
      : k(info.intrinsics), depth(&depth_m) {
    if (depth_m.empty())
      ThrowBadInput(info.depth_path, "no depth image for the occlusion test",
                    "frame " + info.frame_id, "every projected frame needs a depth image");
    if (depth_m.type() != CV_32FC1)
      ThrowBadInput(info.depth_path, "depth image must be CV_32FC1 metres",
                    "type " + std::to_string(depth_m.type()));
    if (k.width <= 0 || k.height <= 0)
      ThrowBadInput(info.rgb_path, "frame intrinsics have no image size",
                    std::to_string(k.width) + "x" + std::to_string(k.height));
    const Eigen::Isometry3d cam_from_world = info.world_from_cam.inverse();
    rotation = cam_from_world.linear();
    translation = cam_from_world.translation();
    same_size = depth_m.cols == k.width && depth_m.rows == k.height;
    sx = static_cast<double>(depth_m.cols) / k.width;
    sy = static_cast<double>(depth_m.rows) / k.height;
    tol = o.depth_tolerance_m;
    min_z = o.min_depth_m;
    invalid_visible = o.invalid_depth_is_visible;
  }

  const float* DepthPixel(int col, int row) const {
    if (same_size) return depth->ptr<float>(row) + col;
    // Pixel centres at integers in both images: continuous edge -0.5 maps to -0.5.
    const int dc = std::clamp(PixelIndex((col + 0.5) * sx - 0.5), 0, depth->cols - 1);
    const int dr = std::clamp(PixelIndex((row + 0.5) * sy - 0.5), 0, depth->rows - 1);
    return depth->ptr<float>(dr) + dc;
  }
};

// A point that projects inside the image, waiting for its depth test.
struct InImagePoint {
  const float* depth_pixel;
  double z_m;
  int col, row;
};

}  // namespace

PointSetProjection ProjectPointSet(const std::vector<Eigen::Vector3d>& scan_points_world,
                                   std::span<const uint32_t> indices, const FrameInfo& info,
                                   const cv::Mat& depth_m, const ProjectionOptions& options,
                                   bool want_pixels) {
  const FrameProjector f(info, depth_m, options);
  PointSetProjection out;
  int min_col = std::numeric_limits<int>::max(), min_row = std::numeric_limits<int>::max();
  int max_col = std::numeric_limits<int>::min(), max_row = std::numeric_limits<int>::min();
  const size_t n_scan = scan_points_world.size();
  // Two passes per chunk: project and prefetch each point's depth pixel, then test the depths.
  // The depth reads of a hires frame miss the cache (neighbouring scan points land on different
  // cache lines); issued together they overlap instead of stalling the loop one by one.
  constexpr size_t kChunk = 64, kPointsAhead = 16;
  std::array<InImagePoint, kChunk> in_image;
  for (size_t begin = 0; begin < indices.size(); begin += kChunk) {
    const size_t end = std::min(indices.size(), begin + kChunk);
    size_t n_in_image = 0;
    for (size_t i = begin; i < end; ++i) {
      const uint32_t idx = indices[i];
      // The scan points of a set are scattered over the scan, so their reads miss too.
      if (i + kPointsAhead < indices.size() && indices[i + kPointsAhead] < n_scan)
        __builtin_prefetch(&scan_points_world[indices[i + kPointsAhead]]);
      if (idx >= n_scan) {
        ++out.num_out_of_range;
        continue;
      }
      ++out.num_points;
      const Eigen::Vector3d p = f.rotation * scan_points_world[idx] + f.translation;
      if (!(p.z() > f.min_z)) continue;
      ++out.num_in_front;
      const double u = f.k.fx * p.x() / p.z() + f.k.cx;
      const double v = f.k.fy * p.y() / p.z() + f.k.cy;
      // Range check in double before the integer conversion (far-off-image points overflow int).
      if (!(u >= -0.5 && u < f.k.width - 0.5 && v >= -0.5 && v < f.k.height - 0.5)) continue;
      const int col = PixelIndex(u), row = PixelIndex(v);
      if (!InsideImage(f.k, col, row)) continue;
      const float* depth_pixel = f.DepthPixel(col, row);
      __builtin_prefetch(depth_pixel);
      in_image[n_in_image++] = {depth_pixel, p.z(), col, row};
    }
    out.num_in_image += n_in_image;
    for (size_t i = 0; i < n_in_image; ++i) {
      const auto [depth_pixel, z_m, col, row] = in_image[i];
      const float d = *depth_pixel;
      const bool valid = d > 0.f && std::isfinite(d);
      if (valid ? std::abs(z_m - static_cast<double>(d)) > f.tol : !f.invalid_visible) continue;
      ++out.num_visible;
      min_col = std::min(min_col, col);
      max_col = std::max(max_col, col);
      min_row = std::min(min_row, row);
      max_row = std::max(max_row, row);
      if (want_pixels) out.visible_pixels.emplace_back(col, row);
    }
  }
  out.visible_fraction =
      out.num_points ? static_cast<double>(out.num_visible) / static_cast<double>(out.num_points)
                     : 0.0;
  if (out.num_visible > 0)
    out.box_px = {min_col - 0.5, min_row - 0.5, max_col + 0.5, max_row + 0.5};
  if (want_pixels) {
    auto& px = out.visible_pixels;
    std::sort(px.begin(), px.end(), [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
      return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
    });
    px.erase(std::unique(px.begin(), px.end()), px.end());
  }
  return out;
}

double MinBoxAreaPx2(const ProjectionOptions& options, int width_px, int height_px) {
  if (options.min_box_area_px2 >= 0) return options.min_box_area_px2;
  if (width_px <= 0 || height_px <= 0)
    throw Error(ErrorKind::kBadInput, {}, "theta_area needs the frame size",
                std::to_string(width_px) + "x" + std::to_string(height_px),
                "expected a positive image width and height");
  // Computed as value * (W * H) / (1920 * 1440) in this order: exact for the reference size.
  const double area = static_cast<double>(width_px) * static_cast<double>(height_px);
  return options.min_box_area_px2_at_1920x1440 * area /
         (static_cast<double>(kReferenceFrameWidthPx) * kReferenceFrameHeightPx);
}

bool PassesThresholds(const PointSetProjection& p, const ProjectionOptions& options, int width_px,
                      int height_px) {
  return p.num_visible > 0 && p.box_px.area() >= MinBoxAreaPx2(options, width_px, height_px) &&
         p.visible_fraction >= options.min_visible_fraction;
}

void LogMinBoxAreaOnce(const ProjectionOptions& options, int width_px, int height_px,
                       const std::string& who) {
  static std::mutex mutex;
  static std::set<std::tuple<double, double, int, int>> seen;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!seen.emplace(options.min_box_area_px2, options.min_box_area_px2_at_1920x1440, width_px,
                      height_px)
             .second)
      return;
  }
  const double v = MinBoxAreaPx2(options, width_px, height_px);
  const std::string size = std::to_string(width_px) + "x" + std::to_string(height_px);
  if (options.min_box_area_px2 >= 0)
    LogInfo(who, ": theta_area = ", v, " px^2 (projection.min_box_area_px2, absolute) for ", size,
            " frames");
  else
    LogInfo(who, ": theta_area = ", v, " px^2 for ", size, " frames (",
            options.min_box_area_px2_at_1920x1440, " px^2 at 1920x1440, scaled by the frame area)");
}

std::vector<ProjectedAnnotation> ProjectAnnotations(
    const std::vector<Eigen::Vector3d>& scan_points_world, const SceneAnnotations& annotations,
    const FrameInfo& info, const cv::Mat& depth_m, const ProjectionOptions& options,
    bool want_pixels) {
  std::vector<ProjectedAnnotation> out;
  for (size_t i = 0; i < annotations.annotations.size(); ++i) {
    const Annotation& a = annotations.annotations[i];
    PointSetProjection p =
        ProjectPointSet(scan_points_world, a.indices, info, depth_m, options, want_pixels);
    if (p.num_visible == 0) continue;
    ProjectedAnnotation pa;
    pa.annotation_idx = i;
    pa.has_label = a.label.has_value();
    pa.label = a.label.value_or(Affordance::kExclude);
    pa.box_px = p.box_px;
    pa.num_points = p.num_points;
    pa.num_visible = p.num_visible;
    pa.num_out_of_range = p.num_out_of_range;
    pa.visible_fraction = p.visible_fraction;
    pa.kept = PassesThresholds(p, options, info.intrinsics.width, info.intrinsics.height);
    pa.visible_pixels = std::move(p.visible_pixels);
    out.push_back(std::move(pa));
  }
  return out;
}

std::array<double, 4> CocoBboxFromBox(const Box2d& b) {
  return {b.x_min + 0.5, b.y_min + 0.5, b.width(), b.height()};
}

Box2d BoxFromCocoBbox(const std::array<double, 4>& xywh) {
  return {xywh[0] - 0.5, xywh[1] - 0.5, xywh[0] - 0.5 + xywh[2], xywh[1] - 0.5 + xywh[3]};
}

}  // namespace fungraph::dataset
