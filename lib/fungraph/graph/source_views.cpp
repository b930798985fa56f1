#include "fungraph/graph/source_views.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "fungraph/core/camera.h"

namespace fungraph::graph {

std::map<std::string, size_t> FrameIndexById(const io::Sequence& sequence) {
  std::map<std::string, size_t> index;
  for (size_t f = 0; f < sequence.size(); ++f) index.emplace(sequence.info(f).frame_id, f);
  return index;
}

cv::Rect SourceBoxPx(const NodeSource& source) {
  const int x0 = static_cast<int>(std::floor(source.x_min_px));
  const int y0 = static_cast<int>(std::floor(source.y_min_px));
  const int x1 = static_cast<int>(std::ceil(source.x_max_px));
  const int y1 = static_cast<int>(std::ceil(source.y_max_px));
  return cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
}

std::optional<cv::Rect> SourceBoxInFrame(const GraphNode& node, const std::string& frame_id) {
  std::optional<cv::Rect> box;
  for (const NodeSource& s : node.sources)
    if (s.frame_id == frame_id) box = box ? (*box | SourceBoxPx(s)) : SourceBoxPx(s);
  return box;
}

std::optional<cv::Rect2d> ProjectBox(const Eigen::AlignedBox3d& box_m, const FrameInfo& info) {
  if (box_m.isEmpty()) return std::nullopt;
  const Eigen::Isometry3d cam_from_world = info.world_from_cam.inverse();
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? box_m.max().x() : box_m.min().x(),
                                 (i & 2) ? box_m.max().y() : box_m.min().y(),
                                 (i & 4) ? box_m.max().z() : box_m.min().z());
    const Eigen::Vector3d p = cam_from_world * corner;
    if (p.z() < 0.05) return std::nullopt;
    const Eigen::Vector2d uv = ProjectToPixel(info.intrinsics, p);
    u0 = std::min(u0, uv.x());
    v0 = std::min(v0, uv.y());
    u1 = std::max(u1, uv.x());
    v1 = std::max(v1, uv.y());
  }
  return cv::Rect2d(u0, v0, u1 - u0, v1 - v0);
}

cv::Rect ClipToImage(const cv::Rect2d& box_px, const PinholeIntrinsics& intrinsics) {
  const cv::Rect2d clipped = box_px & cv::Rect2d(0, 0, intrinsics.width, intrinsics.height);
  return cv::Rect(static_cast<int>(std::floor(clipped.x)), static_cast<int>(std::floor(clipped.y)),
                  static_cast<int>(std::ceil(clipped.width)),
                  static_cast<int>(std::ceil(clipped.height)));
}

cv::Mat FitLongerSide(cv::Mat image, int max_side_px) {
  const int side = std::max(image.cols, image.rows);
  if (side > max_side_px) {
    const double scale = static_cast<double>(max_side_px) / side;
    cv::resize(image, image, cv::Size(), scale, scale, cv::INTER_AREA);
  }
  return image;
}

}  // namespace fungraph::graph
