#include "fungraph/graph/hierarchy.h"

#include <map>
#include <set>

namespace fungraph::graph {

std::vector<std::string> CheckHierarchy(const SceneGraph& graph,
                                        const HierarchyCheckOptions& options) {
  std::vector<std::string> out;
  std::map<std::string, std::set<std::string>> part_sources;  // element -> objects with has_part
  for (const GraphEdge& e : graph.edges()) {
    const GraphNode* s = graph.find(e.source_id);
    const GraphNode* t = graph.find(e.target_id);
    if (!s || !t) {
      out.push_back("edge " + e.source_id + " -> " + e.target_id + ": unknown node");
      continue;
    }
    if (e.relation == "has_part") {
      if (s->kind != NodeKind::kObject || t->kind != NodeKind::kElement)
        out.push_back("has_part " + e.source_id + " -> " + e.target_id +
                      ": must go from an object to an element");
      part_sources[e.target_id].insert(e.source_id);
    } else if (s->kind == NodeKind::kElement || t->kind == NodeKind::kElement) {
      out.push_back(e.relation + " " + e.source_id + " -> " + e.target_id +
                    ": spatial edges join objects only (disjoint children)");
    }
  }
  for (const GraphNode& n : graph.nodes()) {
    if (n.kind != NodeKind::kElement) {
      if (!n.parent_id.empty())
        out.push_back(n.id + ": an object has no parent (got " + n.parent_id + ")");
      continue;
    }
    const auto& sources = part_sources[n.id];
    if (sources.size() > 1) {
      std::string list;
      for (const auto& s : sources) list += (list.empty() ? "" : ", ") + s;
      out.push_back(n.id + ": has_part from several objects (" + list + ")");
    }
    if (n.parent_id.empty()) {
      if (!sources.empty())
        out.push_back(n.id + ": orphan with a has_part edge from " + *sources.begin());
      continue;
    }
    const GraphNode* parent = graph.find(n.parent_id);
    if (!parent || parent->kind != NodeKind::kObject) {
      out.push_back(n.id + ": parent " + n.parent_id + " is not an object of the graph");
      continue;
    }
    if (sources.size() == 1 && *sources.begin() != n.parent_id)
      out.push_back(n.id + ": parent is " + n.parent_id + " but has_part comes from " +
                    *sources.begin());
    if (sources.empty()) out.push_back(n.id + ": no has_part edge from its parent " + n.parent_id);
    if (!n.bbox_m.isEmpty() && !parent->bbox_m.isEmpty()) {
      Eigen::AlignedBox3d grown = parent->bbox_m;
      grown.min().array() -= options.locality_margin_m;
      grown.max().array() += options.locality_margin_m;
      if (!grown.contains(n.bbox_m))
        out.push_back(n.id + ": lies outside its parent " + n.parent_id + " (locality)");
    }
  }
  return out;
}

}  // namespace fungraph::graph
