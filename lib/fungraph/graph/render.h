#pragma once
// Debug view of a graph in one frame: every node's 3D box projected into the image with its id
// and label (objects in orange, elements in cyan). For spot-checks that nodes sit where the
// objects are (docs/pipeline.md shows one on the real 7-Scenes frames).

#include <opencv2/core/mat.hpp>

#include "fungraph/core/scene_graph.h"
#include "fungraph/core/scene_types.h"

namespace fungraph::graph {

// A copy of frame.rgb with the boxes drawn. Boxes with a corner behind the camera are skipped.
cv::Mat RenderGraphOnFrame(const SceneGraph& graph, const Frame& frame, bool elements = true);

}  // namespace fungraph::graph
