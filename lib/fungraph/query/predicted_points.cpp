#include "fungraph/query/predicted_points.h"

#include "fungraph/core/error.h"

namespace fungraph::query {

std::vector<Eigen::Vector3d> AnswerPoints(const SceneGraph& graph, const GroundingAnswer& answer,
                                          bool objects_fallback, const std::string& source) {
  auto node = [&](const std::string& id, NodeKind kind) -> const GraphNode& {
    const GraphNode* n = graph.find(id);
    if (!n || n->kind != kind)
      ThrowBadInput(source,
                    "answer '" + answer.desc_id + "' names " +
                        (kind == NodeKind::kElement ? "an element" : "an object") +
                        " the graph of scene '" + graph.scene_id + "' lacks",
                    id, "were the answers computed on this graph?");
    return *n;
  };
  std::vector<Eigen::Vector3d> points;
  for (const auto& id : answer.element_ids) {
    const auto& p = node(id, NodeKind::kElement).points_m;
    points.insert(points.end(), p.begin(), p.end());
  }
  if (answer.element_ids.empty() && objects_fallback)
    for (const auto& id : answer.object_ids) {
      const auto& p = node(id, NodeKind::kObject).points_m;
      points.insert(points.end(), p.begin(), p.end());
    }
  return points;
}

std::vector<Eigen::Vector3d> AnswerNodePoints(const SceneGraph& graph,
                                              const GroundingAnswer& answer,
                                              const std::string& source) {
  std::vector<Eigen::Vector3d> points;
  for (const auto& id : answer.node_ids) {
    const GraphNode* n = graph.find(id);
    if (!n)
      ThrowBadInput(source,
                    "answer '" + answer.desc_id + "' names a node the graph of scene '" +
                        graph.scene_id + "' lacks",
                    id, "were the answers computed on this graph?");
    points.insert(points.end(), n->points_m.begin(), n->points_m.end());
  }
  return points;
}

std::vector<PredictedPointSet> PredictedPointSets(const SceneGraph& graph,
                                                  const GroundingResult& result,
                                                  bool objects_fallback,
                                                  const std::string& source) {
  std::vector<PredictedPointSet> sets;
  for (const auto& a : result.answers)
    sets.push_back({a.desc_id, a.description, a.confidence,
                    result.answer_kind == kAnswerObjects
                        ? AnswerNodePoints(graph, a, source)
                        : AnswerPoints(graph, a, objects_fallback, source)});
  return sets;
}

}  // namespace fungraph::query
