#include "fungraph/graph/association.h"

namespace fungraph::graph {

int ChooseParentByContact(const Points& element, const std::vector<const PointGrid*>& candidates,
                          double contact_radius_m) {
  if (candidates.empty()) return -1;
  if (contact_radius_m <= 0) return 0;
  int best = -1;
  double best_contact = 0;  // a candidate must touch the element at all
  for (size_t c = 0; c < candidates.size(); ++c) {
    const double contact = Overlap(element, *candidates[c], contact_radius_m);
    if (contact > best_contact) {
      best_contact = contact;
      best = static_cast<int>(c);
    }
  }
  return best;
}

}  // namespace fungraph::graph
