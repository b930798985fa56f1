#pragma once
// What evaluation needs from an answer: the 3D points it predicts. The prediction of a task is
// the union of its element nodes' points (points_m, world frame); eval associates them to the
// laser scan (eval/scan_association.h) for per-query IoU and Task 2 submissions.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "fungraph/query/grounding.h"

namespace fungraph::query {

struct PredictedPointSet {
  std::string desc_id;
  std::string description;
  double confidence = 0;
  std::vector<Eigen::Vector3d> points_m;  // empty when the answer has no element (or no points)
};

// Union of the points of answer.element_ids, in element order. With `objects_fallback`, an
// answer without elements uses its objects' points instead. Throws kBadInput naming `source`, the
// description and the id when an answer names a node the graph lacks (answers from another graph).
std::vector<Eigen::Vector3d> AnswerPoints(const SceneGraph& graph, const GroundingAnswer& answer,
                                          bool objects_fallback = false,
                                          const std::string& source = {});

// Union of the points of every node in answer.node_ids (objects and elements), in answer order:
// the prediction of an object answer (answer_kind "objects", the ConceptGraphs-style baseline of
// paper Table IV). Throws kBadInput like AnswerPoints for an id the graph lacks.
std::vector<Eigen::Vector3d> AnswerNodePoints(const SceneGraph& graph,
                                              const GroundingAnswer& answer,
                                              const std::string& source = {});

// One set per answer, in answer order: AnswerNodePoints when result.answer_kind is "objects",
// else AnswerPoints.
std::vector<PredictedPointSet> PredictedPointSets(const SceneGraph& graph,
                                                  const GroundingResult& result,
                                                  bool objects_fallback = false,
                                                  const std::string& source = {});

}  // namespace fungraph::query
