#include "fungraph/graph/render.h"

#include <array>
#include <opencv2/imgproc.hpp>

namespace fungraph::graph {

cv::Mat RenderGraphOnFrame(const SceneGraph& graph, const Frame& frame, bool elements) {
  cv::Mat out = frame.rgb.empty()
                    ? cv::Mat(frame.info.intrinsics.height, frame.info.intrinsics.width, CV_8UC3,
                              cv::Scalar(0, 0, 0))
                    : frame.rgb.clone();
  const Eigen::Isometry3d cam_from_world = frame.info.world_from_cam.inverse();
  const PinholeIntrinsics& k = frame.info.intrinsics;
  const double scale = std::max(1.0, out.cols / 640.0);
  for (const GraphNode& n : graph.nodes()) {
    if (n.bbox_m.isEmpty() || (!elements && n.kind == NodeKind::kElement)) continue;
    std::array<cv::Point, 8> px;
    bool visible = true;
    for (int i = 0; i < 8 && visible; ++i) {
      const Eigen::Vector3d corner((i & 1) ? n.bbox_m.max().x() : n.bbox_m.min().x(),
                                   (i & 2) ? n.bbox_m.max().y() : n.bbox_m.min().y(),
                                   (i & 4) ? n.bbox_m.max().z() : n.bbox_m.min().z());
      const Eigen::Vector3d p = cam_from_world * corner;
      if (p.z() < 0.05) {
        visible = false;
        break;
      }
      const Eigen::Vector2d uv = ProjectToPixel(k, p);
      px[static_cast<size_t>(i)] =
          cv::Point(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
    }
    if (!visible) continue;
    const cv::Scalar color =
        n.kind == NodeKind::kObject ? cv::Scalar(0, 140, 255) : cv::Scalar(255, 255, 0);
    static const int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                      {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : kEdges)
      cv::line(out, px[e[0]], px[e[1]], color, static_cast<int>(scale), cv::LINE_AA);
    cv::Point top = px[0];
    for (const auto& p : px)
      if (p.y < top.y) top = p;
    const std::string text = n.id + " " + n.label;
    cv::putText(out, text, top + cv::Point(2, -4), cv::FONT_HERSHEY_SIMPLEX, 0.45 * scale,
                cv::Scalar(0, 0, 0), static_cast<int>(3 * scale), cv::LINE_AA);
    cv::putText(out, text, top + cv::Point(2, -4), cv::FONT_HERSHEY_SIMPLEX, 0.45 * scale, color,
                static_cast<int>(scale), cv::LINE_AA);
  }
  return out;
}

}  // namespace fungraph::graph
