#pragma once
// Per-frame detection stages before lifting (paper Sec. III-C, Detection): the confidence and
// box-area filters, and the association of functional elements to objects by box containment.
// Pure functions of one frame's detections.

#include <cstddef>
#include <vector>

#include "fungraph/core/detection.h"
#include "fungraph/graph/options.h"

namespace fungraph::graph {

struct FilterCounts {
  size_t in = 0;                // detections received
  size_t outside_image = 0;     // box empty after clipping to the image
  size_t elements_dropped = 0;  // element detections dropped by keep_elements = false
  // Score below its kind's threshold (or not finite); low_confidence is the sum of the two.
  size_t low_confidence = 0;
  size_t low_confidence_objects = 0;   // score < min_object_confidence
  size_t low_confidence_elements = 0;  // score < min_element_confidence
  size_t too_large = 0;                // box area / image area > max_box_area_ratio
  size_t kept = 0;
  FilterCounts& operator+=(const FilterCounts& o);
};

struct FilteredDetections {
  std::vector<Detection> kept;     // input order, boxes clipped to the image
  std::vector<size_t> kept_index;  // kept[i] is detections[kept_index[i]] of the input
  FilterCounts counts;
};

// Clips every box to [0, width] x [0, height], then drops, in this order, boxes left empty,
// element detections when keep_elements is false, scores below their kind's threshold
// (min_object_confidence / min_element_confidence) and boxes covering more than the allowed share
// of the image. in = outside_image + elements_dropped + low_confidence + too_large + kept.
// `image_width` / `image_height` > 0 (the rgb image the boxes refer to).
FilteredDetections FilterDetections(const std::vector<Detection>& detections, int image_width,
                                    int image_height, const DetectionFilterOptions& options);

// All object detections whose box holds an element's box by at least min_fraction_inside, best
// first: the one containing the largest fraction, then the smallest box (the most specific
// object: an oven inside a kitchen unit), then the lower index (empty for objects and unattached
// elements).
std::vector<std::vector<int>> ElementParentCandidates(const std::vector<Detection>& detections,
                                                      const AssociationOptions& options);

}  // namespace fungraph::graph
