#include "fungraph/eval/parent_links.h"

#include <algorithm>
#include <limits>
#include <map>

#include "fungraph/eval/index_sets.h"

namespace fungraph::eval {
namespace {

constexpr uint32_t kNoOwner = std::numeric_limits<uint32_t>::max();

}  // namespace

const char* LinkStatusName(LinkStatus s) {
  switch (s) {
    case LinkStatus::kElementMissed:
      return "element_missed";
    case LinkStatus::kLinked:
      return "linked";
    case LinkStatus::kOrphan:
      return "orphan";
    case LinkStatus::kWrongParent:
      return "wrong_parent";
    case LinkStatus::kNoGtParent:
      return "no_gt_parent";
  }
  return "?";
}

ParentLinkResult ScoreParentLinks(const std::vector<LinkGtObject>& objects,
                                  const std::vector<LinkGtElement>& elements,
                                  const std::vector<LinkNode>& nodes, size_t vertex_count,
                                  const ParentLinkOptions& options) {
  // Owner object of each scan vertex; element vertices belong to the element's parent.
  std::vector<uint32_t> owner(vertex_count, kNoOwner);
  std::map<std::string, uint32_t> object_idx;
  for (size_t o = 0; o < objects.size(); ++o) {
    object_idx[objects[o].object_id] = static_cast<uint32_t>(o);
    for (uint32_t v : objects[o].indices)
      if (v < vertex_count) owner[v] = static_cast<uint32_t>(o);
  }
  for (const auto& e : elements) {
    const auto it = object_idx.find(e.parent_object_id);
    if (it == object_idx.end()) continue;
    for (uint32_t v : e.indices)
      if (v < vertex_count) owner[v] = it->second;
  }
  // GT object of every object node.
  std::map<std::string, std::string> node_object;
  std::vector<bool> object_detected(objects.size(), false);
  for (const auto& n : nodes) {
    if (n.is_element || n.indices.empty()) continue;
    std::map<uint32_t, size_t> votes;
    for (uint32_t v : n.indices)
      if (v < vertex_count && owner[v] != kNoOwner) ++votes[owner[v]];
    uint32_t best = kNoOwner;
    size_t best_votes = 0;
    for (const auto& [o, count] : votes)
      if (count > best_votes) best = o, best_votes = count;  // ties: the lower object index
    if (best == kNoOwner ||
        static_cast<double>(best_votes) < options.min_object_share * n.indices.size())
      continue;
    node_object[n.id] = objects[best].object_id;
    object_detected[best] = true;
  }

  ParentLinkResult r;
  for (const auto& gt : elements) {
    ElementLink link;
    link.annot_id = gt.annot_id;
    link.name = gt.name;
    link.gt_parent = gt.parent_object_id;
    const auto parent_it = object_idx.find(gt.parent_object_id);
    link.gt_parent_detected = parent_it != object_idx.end() && object_detected[parent_it->second];
    const std::vector<uint32_t> gt_indices = SortedUnique(gt.indices);
    const LinkNode* best = nullptr;
    for (const auto& n : nodes) {
      if (!n.is_element || n.indices.empty() || gt_indices.empty()) continue;
      const size_t inter = IntersectionSize(gt_indices, n.indices);
      const double iou = static_cast<double>(inter) /
                         static_cast<double>(gt_indices.size() + n.indices.size() - inter);
      if (iou > link.element_iou) link.element_iou = iou, best = &n;
    }
    ++r.elements_total;
    if (best == nullptr || link.element_iou < options.min_element_iou) {
      r.elements.push_back(std::move(link));
      continue;
    }
    ++r.elements_matched;
    link.element_node = best->id;
    link.parent_node = best->parent_id;
    const auto mapped = node_object.find(best->parent_id);
    if (mapped != node_object.end()) link.parent_node_gt = mapped->second;
    if (gt.parent_object_id.empty())
      link.status = LinkStatus::kNoGtParent;
    else if (best->parent_id.empty())
      link.status = LinkStatus::kOrphan;
    else if (link.parent_node_gt == gt.parent_object_id)
      link.status = LinkStatus::kLinked;
    else
      link.status = LinkStatus::kWrongParent;
    if (link.gt_parent_detected) {
      ++r.parent_detected;
      if (link.status == LinkStatus::kLinked) ++r.linked_with_parent_detected;
      if (link.status == LinkStatus::kOrphan) ++r.orphan_with_parent_detected;
      if (link.status == LinkStatus::kWrongParent) ++r.wrong_with_parent_detected;
    }
    r.elements.push_back(std::move(link));
  }
  return r;
}

}  // namespace fungraph::eval
