#include "fungraph/query/rule_grounder.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "fungraph/query/task_lexicon.h"

namespace fungraph::query {
namespace {

constexpr double kMinFrontNorm_m = 0.02;

Eigen::Vector3d UnitUp(const QueryOptions& o) {
  Eigen::Vector3d up(o.up_axis.size() > 0 ? o.up_axis[0] : 0,
                     o.up_axis.size() > 1 ? o.up_axis[1] : 0,
                     o.up_axis.size() > 2 ? o.up_axis[2] : 1);
  return up.norm() > 0 ? up.normalized() : Eigen::Vector3d::UnitZ();
}

Eigen::Vector3d HorizontalPart(const Eigen::Vector3d& v, const Eigen::Vector3d& up) {
  return v - v.dot(up) * up;
}

// A node's box; a node without one is a point at its centre.
Eigen::AlignedBox3d BoxOf(const GraphNode& n) {
  if (!n.bbox_m.isEmpty()) return n.bbox_m;
  return Eigen::AlignedBox3d(n.center_m, n.center_m);
}

// Per-axis gap between two boxes (0 where they overlap).
Eigen::Vector3d BoxGap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  Eigen::Vector3d gap;
  for (int k = 0; k < 3; ++k)
    gap[k] = std::max({0.0, a.min()[k] - b.max()[k], b.min()[k] - a.max()[k]});
  return gap;
}

double BoxDistance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return BoxGap(a, b).norm();
}

Eigen::Vector3d SceneCentroid(const SceneGraph& graph) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& n : graph.nodes())
    if (n.kind == NodeKind::kObject) {
      sum += n.center_m;
      ++count;
    }
  if (count == 0)
    for (const auto& n : graph.nodes()) {
      sum += n.center_m;
      ++count;
    }
  return count ? Eigen::Vector3d(sum / count) : Eigen::Vector3d::Zero();
}

// Front of a group of elements without a parent: toward the room's middle.
Eigen::Vector3d FrontToward(const Eigen::Vector3d& from, const Eigen::Vector3d& scene_centroid,
                            const Eigen::Vector3d& up) {
  const Eigen::Vector3d d = HorizontalPart(scene_centroid - from, up);
  if (d.norm() >= kMinFrontNorm_m) return d.normalized();
  Eigen::Vector3d x = HorizontalPart(Eigen::Vector3d::UnitX(), up);
  if (x.norm() < 1e-6) x = HorizontalPart(Eigen::Vector3d::UnitY(), up);
  return x.normalized();
}

double Sigmoid01(bool condition) { return condition ? 1.0 : 0.1; }

std::string Fixed(double v) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << v;
  return out.str();
}

// Clusters values (sorted descending when `descending`) into runs whose neighbours differ by at
// most `tol`. Returns the clusters as lists of indices into `values`, in sorted order.
std::vector<std::vector<size_t>> Cluster1d(const std::vector<double>& values, double tol,
                                           bool descending) {
  std::vector<size_t> order(values.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return descending ? values[a] > values[b] : values[a] < values[b];
  });
  std::vector<std::vector<size_t>> clusters;
  for (size_t k = 0; k < order.size(); ++k) {
    if (k == 0 || std::abs(values[order[k]] - values[order[k - 1]]) > tol) clusters.emplace_back();
    clusters.back().push_back(order[k]);
  }
  return clusters;
}

struct ReferenceContext {
  const SceneGraph& graph;
  const QueryOptions& options;
  Eigen::Vector3d up;
  Eigen::Vector3d scene_centroid;
};

// Does a graph edge state `relation` between `a` (candidate side) and `b` (reference)?
bool EdgeStates(const SceneGraph& graph, const std::string& a, const std::string& b,
                Relation relation) {
  for (const auto& e : graph.edges()) {
    const bool forward = e.source_id == a && e.target_id == b;
    const bool backward = e.source_id == b && e.target_id == a;
    if (!forward && !backward) continue;
    if (relation == Relation::kNear && e.relation == "next_to") return true;
    if (relation == Relation::kOn && forward && e.relation == "on_top_of") return true;
    if (relation == Relation::kSupports && backward && e.relation == "on_top_of") return true;
    if (relation == Relation::kAbove &&
        ((forward && e.relation == "above") || (backward && e.relation == "below")))
      return true;
    if (relation == Relation::kBelow &&
        ((forward && e.relation == "below") || (backward && e.relation == "above")))
      return true;
  }
  return false;
}

// Score in [0, 1] of one spatial relation between a candidate (element + parent) and the best
// matching reference node(s). Returns -1 when no graph node names the reference.
double ReferenceScore(const ReferenceContext& ctx, const GraphNode& element,
                      const GraphNode* parent, const SpatialReference& ref) {
  const double s = ctx.options.reference_distance_scale_m;
  // Nodes naming each noun, with how well they match.
  std::vector<std::vector<std::pair<const GraphNode*, double>>> resolved;
  for (const auto& noun : ref.nouns) {
    std::vector<std::pair<const GraphNode*, double>> nodes;
    // Objects first ("next to the door" is the door, not every door knob); elements only when
    // no object carries the name ("next to the socket").
    for (const NodeKind kind : {NodeKind::kObject, NodeKind::kElement}) {
      for (const auto& n : ctx.graph.nodes()) {
        if (n.kind != kind) continue;
        if (n.id == element.id || (parent && n.id == parent->id)) continue;
        if (parent && n.kind == NodeKind::kElement && n.parent_id == parent->id) continue;
        const double m = LabelMatch(noun, n.label);
        if (m >= 0.6) nodes.push_back({&n, m});
      }
      if (!nodes.empty()) break;
    }
    if (nodes.empty()) return -1;
    resolved.push_back(std::move(nodes));
  }
  const GraphNode& body = parent ? *parent : element;  // for on / supports / above / below
  const Eigen::AlignedBox3d element_box = BoxOf(element);
  const Eigen::AlignedBox3d body_box = BoxOf(body);
  const Eigen::Vector3d& up = ctx.up;

  auto single = [&](const GraphNode& r) -> double {
    const Eigen::AlignedBox3d rbox = BoxOf(r);
    const bool edge = EdgeStates(ctx.graph, body.id, r.id, ref.relation) ||
                      EdgeStates(ctx.graph, element.id, r.id, ref.relation);
    double g = 0;
    switch (ref.relation) {
      case Relation::kNear:
      case Relation::kBetween:
        g = std::exp(-BoxDistance(element_box, rbox) / s);
        break;
      // Vertical relations: the right side (1 or 0.1) times horizontal closeness of the centres
      // ("the cabinet under the sink" is the one centred under it, not its neighbour).
      case Relation::kAbove:
        g = Sigmoid01(body.center_m.dot(up) > r.center_m.dot(up)) *
            std::exp(-HorizontalPart(body.center_m - r.center_m, up).norm() / s);
        break;
      case Relation::kBelow:
        g = Sigmoid01(body.center_m.dot(up) < r.center_m.dot(up)) *
            std::exp(-HorizontalPart(body.center_m - r.center_m, up).norm() / s);
        break;
      case Relation::kOn:
        g = Sigmoid01(body.center_m.dot(up) > r.center_m.dot(up)) *
            std::exp(-(HorizontalPart(body.center_m - r.center_m, up).norm() +
                       BoxDistance(body_box, rbox)) /
                     s);
        break;
      case Relation::kSupports:
        g = Sigmoid01(body.center_m.dot(up) < r.center_m.dot(up)) *
            std::exp(-(HorizontalPart(body.center_m - r.center_m, up).norm() +
                       BoxDistance(body_box, rbox)) /
                     s);
        break;
      case Relation::kLeftOf:
      case Relation::kRightOf: {
        const Eigen::Vector3d front = r.kind == NodeKind::kObject
                                          ? ObjectFront(ctx.graph, r.id, up)
                                          : FrontToward(r.center_m, ctx.scene_centroid, up);
        const Eigen::Vector3d right = (-front).cross(up).normalized();
        const double side = (element.center_m - r.center_m).dot(right);
        g = Sigmoid01(ref.relation == Relation::kRightOf ? side > 0 : side < 0) *
            std::exp(-BoxDistance(element_box, rbox) / s);
        break;
      }
    }
    return edge ? std::max(g, 1.0) : g;
  };

  if (ref.relation == Relation::kBetween && resolved.size() == 2) {
    double best = 0;
    for (const auto& [a, ma] : resolved[0])
      for (const auto& [b, mb] : resolved[1]) {
        if (a == b) continue;
        const double excess = BoxDistance(element_box, BoxOf(*a)) +
                              BoxDistance(element_box, BoxOf(*b)) -
                              BoxDistance(BoxOf(*a), BoxOf(*b));
        best = std::max(best, ma * mb * std::exp(-std::max(0.0, excess) / s));
      }
    return best;
  }
  // Several nouns ("with the vase and the picture on top"): mean of each noun's best node.
  double sum = 0;
  for (const auto& nodes : resolved) {
    double best = 0;
    for (const auto& [n, m] : nodes) best = std::max(best, m * single(*n));
    sum += best;
  }
  return sum / static_cast<double>(resolved.size());
}

// Mean ReferenceScore over the task's references that some graph node names (0 without any).
double MeanReferenceScore(const ReferenceContext& ctx, const GraphNode& node,
                          const GraphNode* parent, const std::vector<SpatialReference>& refs) {
  double sum = 0;
  int count = 0;
  for (const auto& ref : refs) {
    const double r = ReferenceScore(ctx, node, parent, ref);
    if (r < 0) continue;  // nothing in the graph names the reference
    sum += r;
    ++count;
  }
  return count ? sum / count : 0.0;
}

double AttributeScore(const std::vector<std::string>& attributes, const GraphNode& element,
                      const GraphNode* parent) {
  if (attributes.empty()) return 0;
  std::set<std::string> words;
  for (const auto* n : {&element, parent})
    if (n) {
      std::string label = n->label;
      std::replace(label.begin(), label.end(), '_', ' ');
      for (auto& w : Tokenize(label)) words.insert(w);
    }
  int hits = 0;
  for (const auto& a : attributes) {
    // A compound modifier ("kitchen cabinet" -> "kitchen") may be several words.
    bool all = true;
    for (const auto& w : Tokenize(a)) all = all && words.count(w) > 0;
    hits += all ? 1 : 0;
  }
  return static_cast<double>(hits) / static_cast<double>(attributes.size());
}

}  // namespace

Eigen::Vector3d ObjectFront(const SceneGraph& graph, const std::string& object_id,
                            const Eigen::Vector3d& up) {
  const GraphNode& object = graph.get(object_id);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& child_id : graph.ChildrenOf(object_id)) {
    sum += graph.get(child_id).center_m;
    ++count;
  }
  if (count > 0) {
    const Eigen::Vector3d d = HorizontalPart(sum / count - object.center_m, up);
    if (d.norm() >= kMinFrontNorm_m) return d.normalized();
  }
  return FrontToward(object.center_m, SceneCentroid(graph), up);
}

RuleGrounder::RuleGrounder(QueryOptions options) : options_(std::move(options)) {
  QueryOptions::Table().Validate(options_, "rule grounder options");
}

GroundingAnswer RuleGrounder::Ground(const SceneGraph& graph, const TaskQuery& query) {
  const ParsedTask task = ParseTask(query.description);
  if (options_.answer_kind == kAnswerObjects) return GroundObjects(graph, query, task);
  return GroundParsed(graph, query, task);
}

namespace {

// The noun an object answer must match: the target, else the goal, the part, the element noun.
const NounRef* ObjectNoun(const ParsedTask& task) {
  if (task.target) return &*task.target;
  if (task.goal) return &*task.goal;
  if (task.part) return &*task.part;
  if (task.element) return &*task.element;
  return nullptr;
}

}  // namespace

std::vector<ObjectCandidateScore> RuleGrounder::ScoreObjects(const SceneGraph& graph,
                                                             const ParsedTask& task) const {
  const ReferenceContext ctx{graph, options_, UnitUp(options_), SceneCentroid(graph)};
  const NounRef* noun = ObjectNoun(task);
  std::vector<ObjectCandidateScore> scores;
  for (const auto& o : graph.nodes()) {
    if (o.kind != NodeKind::kObject) continue;
    ObjectCandidateScore c;
    c.object_id = o.id;
    if (noun) c.object = LabelMatch(*noun, o.label);
    c.attribute = AttributeScore(task.attributes, o, nullptr);
    c.reference = MeanReferenceScore(ctx, o, nullptr, task.references);
    c.total = options_.object_weight * c.object + options_.attribute_weight * c.attribute +
              options_.reference_weight * c.reference;
    scores.push_back(c);
  }
  return scores;
}

GroundingAnswer RuleGrounder::GroundObjects(const SceneGraph& graph, const TaskQuery& query,
                                            const ParsedTask& task) const {
  GroundingAnswer answer;
  answer.desc_id = query.desc_id;
  answer.description = query.description;
  std::ostringstream why;
  why << "parse: " << task.Summary() << ". answer_kind objects: ";
  const std::vector<ObjectCandidateScore> scores = ScoreObjects(graph, task);
  if (scores.empty()) {
    answer.explanation = why.str() + "the graph has no object nodes.";
    return answer;
  }
  const NounRef* noun = ObjectNoun(task);
  auto any = [&](double ObjectCandidateScore::*term) {
    return std::any_of(scores.begin(), scores.end(),
                       [&](const ObjectCandidateScore& c) { return c.*term > 0; });
  };
  double max_total = 0;
  if (noun) max_total += options_.object_weight;
  if (any(&ObjectCandidateScore::attribute)) max_total += options_.attribute_weight;
  if (any(&ObjectCandidateScore::reference)) max_total += options_.reference_weight;
  size_t best_idx = 0;
  for (size_t i = 1; i < scores.size(); ++i)
    if (scores[i].total > scores[best_idx].total) best_idx = i;
  const ObjectCandidateScore& best = scores[best_idx];
  if (max_total <= 0 || best.total <= 0) {
    answer.explanation = why.str() + "no object node matches the task.";
    return answer;
  }
  // A plural target ("open the cabinets") takes every object as good as the best one.
  const bool plural = noun && noun->plural;
  std::set<std::string> chosen;
  bool guessed = false;
  for (const auto& c : scores) {
    if (c.total < best.total - 0.05) continue;
    if (&c == &best || plural)
      chosen.insert(c.object_id);
    else
      guessed = true;
  }
  double confidence = std::clamp(best.total / max_total * (guessed ? 0.7 : 1.0), 0.0, 1.0);
  why << "best " << best.object_id << " '" << graph.get(best.object_id).label << "' score "
      << Fixed(best.total) << "/" << Fixed(max_total) << " (obj " << Fixed(best.object) << ", attr "
      << Fixed(best.attribute) << ", ref " << Fixed(best.reference) << ")";
  if (guessed) why << "; an equally good object was left out";
  if (confidence < options_.min_confidence) {
    why << "; confidence " << Fixed(confidence) << " below min_confidence: no answer";
    answer.explanation = why.str();
    return answer;
  }
  for (const auto& n : graph.nodes())
    if (chosen.count(n.id)) answer.node_ids.push_back(n.id);
  answer.confidence = confidence;
  why << "; selected " << answer.node_ids.size() << " object(s)";
  answer.explanation = why.str();
  ClassifyNodeIds(graph, answer);
  return answer;
}

std::vector<CandidateScore> RuleGrounder::Score(const SceneGraph& graph,
                                                const ParsedTask& task) const {
  const ReferenceContext ctx{graph, options_, UnitUp(options_), SceneCentroid(graph)};
  std::map<Affordance, double> expected;
  for (const auto& aw : task.affordances) expected[aw.affordance] = aw.weight;
  const bool use_part = task.part && task.part->concept_name != "part" &&
                        !(task.target && task.target->concept_name == task.part->concept_name);

  std::vector<CandidateScore> scores;
  for (const auto& e : graph.nodes()) {
    if (e.kind != NodeKind::kElement) continue;
    const GraphNode* p = e.parent_id.empty() ? nullptr : graph.find(e.parent_id);
    CandidateScore c;
    c.element_id = e.id;
    if (expected.empty()) {
      c.affordance = 0.5;  // the task implies nothing: every element is equally plausible
    } else if (e.affordance) {
      const auto it = expected.find(*e.affordance);
      c.affordance = it == expected.end() ? 0.0 : it->second;
    }
    if (task.target) {
      const double parent_match = p ? LabelMatch(*task.target, p->label) : 0.0;
      const double own_match = LabelMatch(*task.target, e.label);
      // The contextual label ("freezer handle") is the finer evidence: it breaks ties. A target
      // that only stands in for the part ("Open the door") must be the parent itself, not any
      // element whose name mentions a door.
      c.object = task.target_from_part ? parent_match
                                       : 0.8 * std::max(parent_match, own_match) + 0.2 * own_match;
    }
    if (task.element) c.element = LabelMatch(*task.element, e.label);
    if (use_part)
      c.part =
          std::max(LabelMatch(*task.part, e.label), p ? LabelMatch(*task.part, p->label) : 0.0);
    c.attribute = AttributeScore(task.attributes, e, p);
    c.reference = MeanReferenceScore(ctx, e, p, task.references);
    c.total = options_.affordance_weight * c.affordance + options_.object_weight * c.object +
              options_.element_weight * c.element + options_.part_weight * c.part +
              options_.attribute_weight * c.attribute + options_.reference_weight * c.reference;
    // An element that cannot perform the action is a poor answer however well it is named.
    if (!expected.empty() && c.affordance == 0) c.total *= 0.5;
    scores.push_back(c);
  }
  return scores;
}

GroundingAnswer RuleGrounder::GroundParsed(const SceneGraph& graph, const TaskQuery& query,
                                           const ParsedTask& task) const {
  GroundingAnswer answer;
  answer.desc_id = query.desc_id;
  answer.description = query.description;
  std::ostringstream why;
  why << "parse: " << task.Summary() << ". ";

  const std::vector<CandidateScore> scores = Score(graph, task);
  if (scores.empty()) {
    answer.explanation = why.str() + "The graph has no functional-element nodes.";
    return answer;
  }
  // The largest score this task could reach: terms that were asked for and that some candidate
  // can satisfy (a colour no label mentions does not lower every confidence).
  double max_total = options_.affordance_weight;
  auto any = [&](double CandidateScore::*term) {
    return std::any_of(scores.begin(), scores.end(),
                       [&](const CandidateScore& c) { return c.*term > 0; });
  };
  if (task.target) max_total += options_.object_weight;
  if (task.element) max_total += options_.element_weight;
  if (any(&CandidateScore::part)) max_total += options_.part_weight;
  if (any(&CandidateScore::attribute)) max_total += options_.attribute_weight;
  if (any(&CandidateScore::reference)) max_total += options_.reference_weight;

  size_t best_idx = 0;
  for (size_t i = 1; i < scores.size(); ++i)
    if (scores[i].total > scores[best_idx].total) best_idx = i;
  const CandidateScore& best = scores[best_idx];
  const GraphNode& best_node = graph.get(best.element_id);
  const std::string best_parent = best_node.parent_id;

  // The group qualifiers choose from.
  std::vector<const CandidateScore*> group;
  for (const auto& c : scores) {
    if (c.total < best.total - options_.group_margin) continue;
    if (!task.want_all && graph.get(c.element_id).parent_id != best_parent) continue;
    group.push_back(&c);
  }

  const Eigen::Vector3d up = UnitUp(options_);
  Eigen::Vector3d front;
  if (!best_parent.empty() && graph.has(best_parent)) {
    front = ObjectFront(graph, best_parent, up);
  } else {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto* c : group) centroid += graph.get(c->element_id).center_m;
    front = FrontToward(centroid / static_cast<double>(group.size()), SceneCentroid(graph), up);
  }
  const Eigen::Vector3d right = (-front).cross(up).normalized();

  double penalty = 1.0;
  std::vector<std::string> filters;
  auto height = [&](const CandidateScore* c) { return graph.get(c->element_id).center_m.dot(up); };
  auto lateral = [&](const CandidateScore* c) {
    return graph.get(c->element_id).center_m.dot(right);
  };
  // Keeps the cluster (row or column) chosen by `pick` among the clusters of `coord`.
  auto keep_cluster = [&](auto coord, double tol, bool descending, const std::string& name,
                          auto pick) {
    std::vector<double> values;
    for (const auto* c : group) values.push_back(coord(c));
    const auto clusters = Cluster1d(values, tol, descending);
    const long chosen = pick(static_cast<long>(clusters.size()));
    std::vector<const CandidateScore*> kept;
    for (size_t idx : clusters[static_cast<size_t>(chosen)]) kept.push_back(group[idx]);
    group = kept;
    filters.push_back(name + " " + std::to_string(chosen + 1) + "/" +
                      std::to_string(clusters.size()));
    return clusters.size();
  };
  auto count_clusters = [&](auto coord, double tol) {
    std::vector<double> values;
    for (const auto* c : group) values.push_back(coord(c));
    return Cluster1d(values, tol, false).size();
  };

  bool vertical_used = false, horizontal_used = false;
  Vertical vertical = task.vertical;
  Horizontal horizontal = task.horizontal;
  if (vertical == Vertical::kMiddle && count_clusters(height, options_.level_tolerance_m) < 2 &&
      horizontal == Horizontal::kNone)
    horizontal = Horizontal::kMiddle;  // "middle" of a single row means the middle column
  if (vertical != Vertical::kNone && group.size() > 1) {
    const size_t levels_before = count_clusters(height, options_.level_tolerance_m);
    if (!(vertical == Vertical::kMiddle && levels_before < 2)) {
      keep_cluster(height, options_.level_tolerance_m, /*descending=*/true,
                   vertical == Vertical::kTop      ? "row top"
                   : vertical == Vertical::kBottom ? "row bottom"
                                                   : "row middle",
                   [&](long n) -> long {
                     if (vertical == Vertical::kTop) return 0;
                     if (vertical == Vertical::kBottom) return n - 1;
                     return (n - 1) / 2;
                   });
      vertical_used = true;
    }
  }
  if (horizontal != Horizontal::kNone && group.size() > 1) {
    keep_cluster(lateral, options_.column_tolerance_m, /*descending=*/false,
                 horizontal == Horizontal::kLeft    ? "column left"
                 : horizontal == Horizontal::kRight ? "column right"
                                                    : "column middle",
                 [&](long n) -> long {
                   if (horizontal == Horizontal::kLeft) return 0;
                   if (horizontal == Horizontal::kRight) return n - 1;
                   return (n - 1) / 2;
                 });
    horizontal_used = true;
  }
  if (task.ordinal != 0 && group.size() > 1) {
    OrdinalFrom from = task.ordinal_from;
    if (from == OrdinalFrom::kDefault) {
      // Drawers are counted from the top; a single row is counted from the left.
      const bool rows = !vertical_used && count_clusters(height, options_.level_tolerance_m) > 1;
      from = rows ? OrdinalFrom::kTop : OrdinalFrom::kLeft;
      if (horizontal_used && !vertical_used) from = OrdinalFrom::kTop;
    }
    const bool vertical_axis = from == OrdinalFrom::kTop || from == OrdinalFrom::kBottom;
    const bool descending = from == OrdinalFrom::kTop || from == OrdinalFrom::kRight;
    auto pick = [&](long n) -> long {
      if (task.ordinal < 0) return n - 1;
      if (task.ordinal > n) {
        penalty *= 0.5;  // "third drawer" of two: take the last, with less confidence
        return n - 1;
      }
      return task.ordinal - 1;
    };
    const std::string name = std::string("ordinal ") + std::to_string(task.ordinal) + " from " +
                             (from == OrdinalFrom::kTop      ? "top"
                              : from == OrdinalFrom::kBottom ? "bottom"
                              : from == OrdinalFrom::kLeft   ? "left"
                                                             : "right");
    if (vertical_axis)
      keep_cluster(height, options_.level_tolerance_m, descending, name, pick);
    else
      keep_cluster(lateral, options_.column_tolerance_m, descending, name, pick);
  }

  // Selection: every remaining element for "both"/"all"/plurals; otherwise the best remaining
  // element with the ones on the same part (same parent, same row, close by: a drawer's two
  // handles, a stovetop's row of knobs).
  const CandidateScore* top = group.front();
  for (const auto* c : group)
    if (c->total > top->total) top = c;
  std::vector<const CandidateScore*> selected;
  if (task.want_all) {
    selected = group;
  } else {
    const GraphNode& t = graph.get(top->element_id);
    for (const auto* c : group) {
      const GraphNode& n = graph.get(c->element_id);
      const bool same =
          c == top || (!t.parent_id.empty() && n.parent_id == t.parent_id &&
                       std::abs((n.center_m - t.center_m).dot(up)) <= options_.level_tolerance_m &&
                       HorizontalPart(n.center_m - t.center_m, up).norm() <= 1.0 &&
                       c->total >= top->total - 0.05);
      if (same) selected.push_back(c);
    }
  }
  // Equally good candidates left out make the answer a guess: others in the group that no
  // qualifier removed, or as good elements of another object.
  bool guessed = false;
  for (const auto* c : group)
    if (std::find(selected.begin(), selected.end(), c) == selected.end() &&
        c->total >= top->total - 0.05)
      guessed = true;
  if (!task.want_all)
    for (const auto& c : scores)
      if (graph.get(c.element_id).parent_id != best_parent && c.total >= top->total - 0.05)
        guessed = true;
  if (guessed) penalty *= 0.7;

  double confidence = max_total > 0 ? top->total / max_total * penalty : 0.0;
  confidence = std::clamp(confidence, 0.0, 1.0);
  why << "best " << top->element_id << " '" << graph.get(top->element_id).label << "'";
  if (!graph.get(top->element_id).parent_id.empty())
    why << " of " << graph.get(top->element_id).parent_id;
  why << " score " << Fixed(top->total) << "/" << Fixed(max_total) << " (aff "
      << Fixed(top->affordance) << ", obj " << Fixed(top->object) << ", elem "
      << Fixed(top->element) << ", part " << Fixed(top->part) << ", attr " << Fixed(top->attribute)
      << ", ref " << Fixed(top->reference) << ")";
  if (!filters.empty()) {
    why << "; filters:";
    for (const auto& f : filters) why << ' ' << f << ';';
  }
  if (confidence < options_.min_confidence) {
    why << "; confidence " << Fixed(confidence) << " below min_confidence: no answer";
    answer.explanation = why.str();
    return answer;
  }
  // Selected elements in graph order, so the output does not depend on score ties.
  std::set<std::string> chosen;
  for (const auto* c : selected) chosen.insert(c->element_id);
  for (const auto& n : graph.nodes())
    if (chosen.count(n.id)) answer.node_ids.push_back(n.id);
  answer.confidence = confidence;
  why << "; selected " << answer.node_ids.size() << " element(s)";
  answer.explanation = why.str();
  ClassifyNodeIds(graph, answer);
  return answer;
}

}  // namespace fungraph::query
