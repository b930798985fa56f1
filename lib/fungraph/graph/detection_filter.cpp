#include "fungraph/graph/detection_filter.h"

#include <algorithm>
#include <cmath>

namespace fungraph::graph {

FilterCounts& FilterCounts::operator+=(const FilterCounts& o) {
  in += o.in;
  outside_image += o.outside_image;
  elements_dropped += o.elements_dropped;
  low_confidence += o.low_confidence;
  low_confidence_objects += o.low_confidence_objects;
  low_confidence_elements += o.low_confidence_elements;
  too_large += o.too_large;
  kept += o.kept;
  return *this;
}

FilteredDetections FilterDetections(const std::vector<Detection>& detections, int image_width,
                                    int image_height, const DetectionFilterOptions& options) {
  FilteredDetections out;
  out.counts.in = detections.size();
  const Box2d image{0, 0, static_cast<double>(image_width), static_cast<double>(image_height)};
  const double image_area = image.area();
  for (size_t idx = 0; idx < detections.size(); ++idx) {
    const Detection& d = detections[idx];
    const bool finite = std::isfinite(d.box_px.x_min) && std::isfinite(d.box_px.x_max) &&
                        std::isfinite(d.box_px.y_min) && std::isfinite(d.box_px.y_max);
    const Box2d clipped = finite ? Intersection(d.box_px, image) : Box2d{};
    const bool element = d.kind == DetectionKind::kElement;
    const double min_score =
        element ? options.min_element_confidence : options.min_object_confidence;
    if (clipped.empty() || image_area <= 0) {
      ++out.counts.outside_image;
    } else if (element && !options.keep_elements) {
      ++out.counts.elements_dropped;
    } else if (!std::isfinite(d.score) || d.score < min_score) {
      ++out.counts.low_confidence;
      ++(element ? out.counts.low_confidence_elements : out.counts.low_confidence_objects);
    } else if (clipped.area() / image_area > options.max_box_area_ratio) {
      ++out.counts.too_large;
    } else {
      Detection kept = d;
      kept.box_px = clipped;
      out.kept.push_back(std::move(kept));
      out.kept_index.push_back(idx);
    }
  }
  out.counts.kept = out.kept.size();
  return out;
}

std::vector<std::vector<int>> ElementParentCandidates(const std::vector<Detection>& detections,
                                                      const AssociationOptions& options) {
  std::vector<std::vector<int>> candidates(detections.size());
  // A fraction computed in floating point can miss 1.0 by an ulp for a box exactly inside.
  constexpr double kSlack = 1e-9;
  for (size_t e = 0; e < detections.size(); ++e) {
    if (detections[e].kind != DetectionKind::kElement) continue;
    std::vector<std::pair<double, int>> scored;  // (fraction, object index)
    for (size_t o = 0; o < detections.size(); ++o) {
      if (detections[o].kind != DetectionKind::kObject) continue;
      const double fraction = FractionInside(detections[e].box_px, detections[o].box_px);
      if (fraction + kSlack < options.min_fraction_inside || fraction <= 0) continue;
      scored.emplace_back(fraction, static_cast<int>(o));
    }
    std::stable_sort(scored.begin(), scored.end(), [&](const auto& a, const auto& b) {
      if (std::abs(a.first - b.first) > kSlack) return a.first > b.first;
      return detections[a.second].box_px.area() < detections[b.second].box_px.area();
    });
    for (const auto& [fraction, o] : scored) candidates[e].push_back(o);
  }
  return candidates;
}

}  // namespace fungraph::graph
