#pragma once
// The 3D half of element-object association: among the object detections whose boxes hold an
// element's box (detection_filter.h: ElementParentCandidates, best 2D candidate first), the one
// the element physically touches. Pure function of the lifted segments.

#include <vector>

#include "fungraph/graph/point_ops.h"

namespace fungraph::graph {

// Index into `candidates` (grids over the candidates' lifted points, cell >= contact_radius_m,
// best 2D candidate first) of the one with the largest share of `element` points within
// `contact_radius_m` of its points; ties keep the earlier candidate. A candidate the element does
// not touch at all is no parent (a socket 30 cm above the floor lies in the floor's box in many
// views): -1 when none touches, or when there is no candidate. contact_radius_m <= 0 keeps the
// paper's 2D rule: the first candidate.
int ChooseParentByContact(const Points& element, const std::vector<const PointGrid*>& candidates,
                          double contact_radius_m);

}  // namespace fungraph::graph
