#pragma once
// Deterministic offline grounder. It parses the task (task_parser.h), scores every functional
// element of the graph, then resolves spatial qualifiers within the best-scoring group.
//
// Score of an element e with parent object p (options weights w_*):
//   w_aff  * weight of e's affordance among the task's expected affordances
// + w_obj  * how well the target noun names p's label or e's contextual label
// + w_elem * element noun ("knob") vs e's label,   w_part * part noun ("drawer") vs the labels
// + w_attr * share of colour/material words found in the labels
// + w_ref  * mean over spatial references of the relation score (graph edge or geometry)
// Group: elements within group_margin of the best score that share the best one's parent.
// Qualifiers ("top", "left", "second from the bottom", "middle") pick rows/columns of the group.
//
// Spatial convention (docs/query.md): heights are along the up axis (options.up_axis). Left and
// right are as seen by a viewer standing in front of the object and facing it. The object's front
// is the horizontal direction from its centre to the centroid of its functional elements (handles
// and knobs sit on the front); when that is degenerate (no children, or centred ones) the
// direction from the object toward the centroid of all object centres (the room's middle, where
// a viewer stands); failing that the world x axis. right = (-front) x up.

#include <string>
#include <vector>

#include "fungraph/query/grounding.h"
#include "fungraph/query/task_parser.h"

namespace fungraph::query {

struct CandidateScore {
  std::string element_id;
  double affordance = 0, object = 0, element = 0, part = 0, attribute = 0, reference = 0;
  double total = 0;
};

// Object-answer mode (query.answer_kind = "objects", the ConceptGraphs-style baseline): score of
// an object node o = w_obj * match(noun, o.label) + w_attr * attribute share + w_ref * mean
// relation score, where the noun is the task's target ("open the fridge" -> refrigerator), else
// its goal, part or element noun. No affordance term and no element is needed.
struct ObjectCandidateScore {
  std::string object_id;
  double object = 0, attribute = 0, reference = 0;
  double total = 0;
};

class RuleGrounder : public Grounder {
 public:
  explicit RuleGrounder(QueryOptions options = {});
  std::string name() const override { return "rules"; }
  std::string answer_kind() const override { return options_.answer_kind; }
  GroundingAnswer Ground(const SceneGraph& graph, const TaskQuery& query) override;
  GroundingAnswer GroundParsed(const SceneGraph& graph, const TaskQuery& query,
                               const ParsedTask& task) const;

  // Every element's score, in node order (for tests and --explain).
  std::vector<CandidateScore> Score(const SceneGraph& graph, const ParsedTask& task) const;

  // Object-answer mode: every object node's score, in node order, and the answer (the best
  // object; every object as good as the best for a plural target). Confidence = best score / the
  // largest score the task could reach, x0.7 when an equally good object was left out; below
  // min_confidence the answer is empty. Qualifiers (top/left/ordinals) are not resolved.
  std::vector<ObjectCandidateScore> ScoreObjects(const SceneGraph& graph,
                                                 const ParsedTask& task) const;
  GroundingAnswer GroundObjects(const SceneGraph& graph, const TaskQuery& query,
                                const ParsedTask& task) const;

 private:
  QueryOptions options_;
};

// Front direction (unit, horizontal) of object `object_id` per the convention above.
Eigen::Vector3d ObjectFront(const SceneGraph& graph, const std::string& object_id,
                            const Eigen::Vector3d& up);

}  // namespace fungraph::query
