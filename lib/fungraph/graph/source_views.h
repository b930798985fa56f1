#pragma once
// Where a graph node can be seen, for the steps that show frames to a VLM (labels.h,
// vlm_relations.h): the boxes of the detections merged into it (GraphNode::sources, by the frame
// ids of the sequence), or, for graphs without sources, its 3D box projected into a frame.

#include <map>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>

#include "fungraph/core/scene_graph.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/io/sequence.h"

namespace fungraph::graph {

// Frame id -> frame index of `sequence`.
std::map<std::string, size_t> FrameIndexById(const io::Sequence& sequence);

// The box of one source, in whole pixels (floor of the minimum, ceil of the maximum).
cv::Rect SourceBoxPx(const NodeSource& source);

// The union of `node`'s source boxes in frame `frame_id`, or nullopt when it was not detected
// there.
std::optional<cv::Rect> SourceBoxInFrame(const GraphNode& node, const std::string& frame_id);

// The 3D box's eight corners projected into `info`'s image, or nullopt when one lies behind the
// camera (closer than 5 cm); not clipped.
std::optional<cv::Rect2d> ProjectBox(const Eigen::AlignedBox3d& box_m, const FrameInfo& info);

// `box_px` clipped to the image of `intrinsics`, in whole pixels.
cv::Rect ClipToImage(const cv::Rect2d& box_px, const PinholeIntrinsics& intrinsics);

// `image` scaled down (area interpolation) so its longer side is at most `max_side_px`: the
// size the VLM steps send.
cv::Mat FitLongerSide(cv::Mat image, int max_side_px);

}  // namespace fungraph::graph
