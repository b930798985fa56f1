#include "fungraph/graph/builder.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>

#include "fungraph/core/error.h"
#include "fungraph/core/in_order_pipeline.h"
#include "fungraph/core/logging.h"
#include "fungraph/core/progress.h"
#include "fungraph/graph/association.h"
#include "fungraph/graph/merge.h"

namespace fungraph::graph {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Per frame

namespace {

// Lifts the kept detections into out.segments (memoised when `lift_memo` is given); returns, per
// kept detection, the index of its segment (-1: the lift failed, counted by outcome).
std::vector<int> LiftKept(const Frame& frame, const FilteredDetections& filtered,
                          const BuilderOptions& options, const BoxSegmenter& segmenter,
                          int frame_position, LiftMemo* lift_memo, FrameSegments& out) {
  const std::vector<Detection>& kept = filtered.kept;
  std::vector<int> segment_of(kept.size(), -1);
  for (size_t i = 0; i < kept.size(); ++i) {
    const size_t detection_idx = filtered.kept_index[i];
    std::optional<LiftResult> memo =
        lift_memo ? lift_memo->Find(frame.info.frame_id, detection_idx) : std::nullopt;
    LiftResult r = memo ? std::move(*memo)
                        : LiftDetection(kept[i], frame.depth_m, frame.info.intrinsics,
                                        frame.info.world_from_cam, options.lifting, segmenter);
    if (lift_memo && !memo) lift_memo->Put(frame.info.frame_id, detection_idx, r);
    if (r.outcome != LiftOutcome::kOk) {
      ++out.lift_failures[LiftOutcomeName(r.outcome)];
      continue;
    }
    r.segment.detection_id = {frame_position, static_cast<int>(detection_idx)};
    segment_of[i] = static_cast<int>(out.segments.size());
    out.segments.push_back(std::move(r.segment));
  }
  return segment_of;
}

// Parent: the lifted candidate the element touches (association.h); an element none of whose
// candidate objects lifted becomes an orphan of this frame. Grids are built once per object.
void AttachElementsToParents(const std::vector<Detection>& kept,
                             const std::vector<std::vector<int>>& candidates,
                             const std::vector<int>& segment_of, double contact_m,
                             FrameSegments& out) {
  std::vector<std::unique_ptr<PointGrid>> grids(out.segments.size());
  for (size_t i = 0; i < kept.size(); ++i) {
    if (kept[i].kind != DetectionKind::kElement || segment_of[i] < 0) continue;
    std::vector<int> lifted;  // segment indices of the lifted candidates, best 2D first
    for (int o : candidates[i])
      if (segment_of[static_cast<size_t>(o)] >= 0)
        lifted.push_back(segment_of[static_cast<size_t>(o)]);
    int p = lifted.empty() ? -1 : lifted.front();
    if (!lifted.empty() && contact_m > 0) {
      std::vector<const PointGrid*> lifted_grids;
      for (int seg : lifted) {
        auto& grid = grids[static_cast<size_t>(seg)];
        if (!grid)
          grid = std::make_unique<PointGrid>(
              out.segments[static_cast<size_t>(seg)].contact_points_m, contact_m);
        lifted_grids.push_back(grid.get());
      }
      const int pick = ChooseParentByContact(
          out.segments[static_cast<size_t>(segment_of[i])].points_m, lifted_grids, contact_m);
      p = pick >= 0 ? lifted[static_cast<size_t>(pick)] : -1;
    }
    out.segments[static_cast<size_t>(segment_of[i])].parent_idx = p;
    (p >= 0 ? out.elements_associated : out.elements_orphan)++;
  }
}

// Removes the element segments without a parent, renumbering the parents of the others.
void DropOrphanElements(FrameSegments& out) {
  std::vector<int> new_idx(out.segments.size(), -1);
  std::vector<Segment> kept_segments;
  for (size_t i = 0; i < out.segments.size(); ++i) {
    const Segment& s = out.segments[i];
    if (s.kind == DetectionKind::kElement && s.parent_idx < 0) {
      ++out.elements_orphan_discarded;
      continue;
    }
    new_idx[i] = static_cast<int>(kept_segments.size());
    kept_segments.push_back(std::move(out.segments[i]));
  }
  for (Segment& s : kept_segments)
    if (s.parent_idx >= 0) s.parent_idx = new_idx[static_cast<size_t>(s.parent_idx)];
  out.segments = std::move(kept_segments);
}

}  // namespace

FrameSegments ProcessFrame(const Frame& frame, const FrameDetections& detections,
                           const BuilderOptions& options, const BoxSegmenter& segmenter,
                           int frame_position, LiftMemo* lift_memo) {
  FrameSegments out;
  out.frame_id = frame.info.frame_id;
  if (detections.frame_id != frame.info.frame_id)
    ThrowBadInput(detections.frame_id, "detections belong to another frame", detections.frame_id,
                  "expected frame '" + frame.info.frame_id + "'");
  const int w = frame.info.intrinsics.width, h = frame.info.intrinsics.height;
  FilteredDetections filtered = FilterDetections(detections.detections, w, h, options.filter);
  out.filter = filtered.counts;
  for (Detection& d : filtered.kept)
    if (d.kind == DetectionKind::kElement && !d.affordance) d.affordance = FindAffordance(d.label);
  const std::vector<std::vector<int>> candidates =
      ElementParentCandidates(filtered.kept, options.association);
  const std::vector<int> segment_of =
      LiftKept(frame, filtered, options, segmenter, frame_position, lift_memo, out);
  AttachElementsToParents(filtered.kept, candidates, segment_of,
                          options.association.contact_radius_m, out);
  for (Segment& s : out.segments) Points().swap(s.contact_points_m);  // not needed past here
  // The paper discards elements without a parent; fungraph keeps them as orphans by default.
  if (!options.association.keep_orphan_elements && out.elements_orphan > 0) DropOrphanElements(out);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Nodes

struct SceneGraphBuilder::DetectionRecord {
  DetectionId id;
  std::string vote;
  NodeSource source;  // frame id, box and score, for GraphNode::sources
};

struct SceneGraphBuilder::Node {
  bool alive = true;
  bool is_object = true;
  int parent = -1;  // elements: node index of the parent object, -1 = orphan
  Points points;
  Eigen::AlignedBox3d bbox;
  std::vector<float> feature;
  std::map<std::string, int> votes;  // objects: class labels; elements: affordance names
  // The distinct detections merged into the node, sorted by id (theta_num counts them; a
  // detection that reached the node twice, through two nodes that merged, counts once).
  using Record = DetectionRecord;
  std::vector<Record> detections;
  double score_sum = 0;  // over `detections`

  int num_detections() const { return static_cast<int>(detections.size()); }
  // Adds a detection unless the node has it already; returns whether it was new.
  bool AddDetection(const Record& r) {
    auto it = std::lower_bound(detections.begin(), detections.end(), r.id,
                               [](const Record& a, const DetectionId& id) { return a.id < id; });
    if (it != detections.end() && it->id == r.id) return false;
    detections.insert(it, r);
    ++votes[r.vote];
    score_sum += r.source.score;
    return true;
  }
  mutable std::unique_ptr<PointGrid> grid;
  double grid_cell = 0;
  NodeBoxIndex* box_index = nullptr;  // the builder's index of this kind's node boxes
  int node_idx = -1;

  void Touch() {
    grid.reset();
    bbox = Bounds(points);
    if (box_index) box_index->Set(node_idx, alive ? bbox : Eigen::AlignedBox3d());
  }
  const PointGrid& Grid(double cell) const {
    if (!grid || grid_cell != cell) {
      grid = std::make_unique<PointGrid>(points, cell);
      const_cast<Node*>(this)->grid_cell = cell;
    }
    return *grid;
  }
  // The node's grid is built only when a merge test needs it (GridRef).
  MergeView View(double cell) const {
    return {&points, GridRef([this, cell]() -> const PointGrid& { return Grid(cell); }), bbox,
            feature, MajorityLabel(votes)};
  }
};

SceneGraphBuilder::SceneGraphBuilder(BuilderOptions options) : options_(std::move(options)) {}
SceneGraphBuilder::~SceneGraphBuilder() = default;

size_t SceneGraphBuilder::num_live_nodes() const {
  return static_cast<size_t>(
      std::count_if(nodes_.begin(), nodes_.end(), [](const auto& n) { return n->alive; }));
}

static std::string VoteKey(const Segment& s) {
  if (s.kind == DetectionKind::kElement && s.affordance)
    return std::string(AffordanceName(*s.affordance));
  return s.label;
}

SceneGraphBuilder::DetectionRecord SceneGraphBuilder::RecordOf(const Segment& s,
                                                               DetectionId id) const {
  const NodeSource source{adding_frame_id_, s.box_px.x_min, s.box_px.y_min,
                          s.box_px.x_max,   s.box_px.y_max, s.score};
  return {id, VoteKey(s), source};
}

SceneGraphBuilder::Node& SceneGraphBuilder::NewNode(const Segment& s, DetectionId id) {
  auto n = std::make_unique<Node>();
  n->is_object = s.kind == DetectionKind::kObject;
  n->points = s.points_m;
  n->feature = s.feature;
  n->AddDetection(RecordOf(s, id));
  n->box_index = n->is_object ? &object_boxes_ : &element_boxes_;
  n->node_idx = static_cast<int>(nodes_.size());
  n->Touch();
  nodes_.push_back(std::move(n));
  return *nodes_.back();
}

void SceneGraphBuilder::MergeSegmentInto(Node& n, const Segment& s, DetectionId id) {
  const int before = n.num_detections();
  if (n.AddDetection(RecordOf(s, id))) UpdateRunningMean(n.feature, before, s.feature);
  if (n.is_object) {
    // Downsampling by construction: only points of new voxel-sized space are added.
    const double r = options_.lifting.object_voxel_m;
    if (r > 0 && r <= options_.object_merge.overlap_radius_m)
      AppendNonRedundant(n.points, n.Grid(options_.object_merge.overlap_radius_m), s.points_m, r);
    else
      AppendNonRedundant(n.points, s.points_m, r);
  } else {
    const double r = options_.element_merge.redundant_radius_m;
    if (r > 0 && r <= options_.element_merge.overlap_radius_m)
      AppendNonRedundant(n.points, n.Grid(options_.element_merge.overlap_radius_m), s.points_m, r);
    else
      AppendNonRedundant(n.points, s.points_m, r);
  }
  if (n.is_object ? options_.object_merge.denoise_every_merge
                  : options_.element_merge.denoise_every_merge)
    Denoise(n);
  n.Touch();
}

void SceneGraphBuilder::Denoise(Node& n) const {
  const double eps =
      n.is_object ? options_.lifting.object_dbscan_eps_m : options_.lifting.element_dbscan_eps_m;
  Points denoised =
      LargestCluster(n.points, eps, static_cast<size_t>(options_.lifting.dbscan_min_points));
  if (!denoised.empty()) n.points = std::move(denoised);
  n.Touch();
}

void SceneGraphBuilder::MergeNodeInto(Node& into, Node& from) {
  // Feature: mean weighted by the number of merged segments.
  if (!from.feature.empty()) {
    if (into.feature.empty()) {
      into.feature = from.feature;
    } else if (into.feature.size() == from.feature.size()) {
      const double a = into.num_detections(), b = from.num_detections();
      for (size_t i = 0; i < into.feature.size(); ++i)
        into.feature[i] =
            static_cast<float>((into.feature[i] * a + from.feature[i] * b) / std::max(1.0, a + b));
    }
  }
  for (const Node::Record& r : from.detections) into.AddDetection(r);
  const double r =
      into.is_object ? options_.lifting.object_voxel_m : options_.element_merge.redundant_radius_m;
  AppendNonRedundant(into.points, from.points, r);
  if (!into.is_object && options_.element_merge.denoise_every_merge) Denoise(into);
  into.Touch();
  if (into.parent < 0) into.parent = from.parent;
  from.alive = false;
  from.detections.clear();
  from.votes.clear();
  from.points.clear();
  from.points.shrink_to_fit();
  from.Touch();
}

int SceneGraphBuilder::AddObjectSegment(const Segment& s, DetectionId id) {
  ++counts_.segments_objects;
  const double r = options_.object_merge.overlap_radius_m;
  std::optional<PointGrid> grid;
  const MergeView view{&s.points_m, LazyGridRef(s.points_m, r, grid), Bounds(s.points_m), s.feature,
                       s.label};
  // Only nodes whose boxes may touch (the decision skips the others first anyway), in node order.
  std::vector<int>& index = near_nodes_;
  object_boxes_.Query(view.bbox_m, r, index);
  std::erase_if(index, [&](int i) { return !nodes_[static_cast<size_t>(i)]->alive; });
  std::vector<MergeView> candidates;
  candidates.reserve(index.size());
  for (int i : index) candidates.push_back(nodes_[static_cast<size_t>(i)]->View(r));
  const ObjectMergeDecision d = DecideObjectMerge(view, candidates, options_.object_merge);
  if (d.candidate_idx < 0) {
    ++counts_.object_new;
    NewNode(s, id);
    return static_cast<int>(nodes_.size() - 1);
  }
  ++counts_.object_merged;
  const int target = index[static_cast<size_t>(d.candidate_idx)];
  MergeSegmentInto(*nodes_[static_cast<size_t>(target)], s, id);
  return target;
}

std::vector<MergeView> SceneGraphBuilder::LiveViews(bool objects, double radius_m,
                                                    std::vector<int>& index) const {
  std::vector<MergeView> views;
  index.clear();
  for (size_t i = 0; i < nodes_.size(); ++i)
    if (nodes_[i]->alive && nodes_[i]->is_object == objects) {
      index.push_back(static_cast<int>(i));
      views.push_back(nodes_[i]->View(radius_m));
    }
  return views;
}

void SceneGraphBuilder::AddElementSegment(const Segment& s, DetectionId id, int parent_node) {
  ++counts_.segments_elements;
  const double r = options_.element_merge.overlap_radius_m;
  std::optional<PointGrid> grid;
  const MergeView view{&s.points_m, LazyGridRef(s.points_m, r, grid), Bounds(s.points_m), s.feature,
                       VoteKey(s)};
  std::vector<MergeView> candidates;
  std::vector<int> index;
  element_boxes_.Query(view.bbox_m, r, near_nodes_);
  for (const int near : near_nodes_) {
    const size_t i = static_cast<size_t>(near);
    const Node& n = *nodes_[i];
    if (!n.alive || n.is_object) continue;
    // With a parent: only that object's elements (paper). An orphan segment may join any element
    // node (orphans_join_any_parent), so an element seen once without its object does not
    // become a duplicate; otherwise only orphan nodes.
    if ((parent_node >= 0 || !options_.element_merge.orphans_join_any_parent) &&
        n.parent != parent_node)
      continue;
    Eigen::AlignedBox3d grown = n.bbox;
    grown.min().array() -= r;
    grown.max().array() += r;
    if (!grown.intersects(view.bbox_m)) continue;
    candidates.push_back(n.View(r));
    index.push_back(static_cast<int>(i));
  }
  const std::vector<int> targets = DecideElementMerge(view, candidates, options_.element_merge);
  if (targets.empty()) {
    ++counts_.element_new;
    Node& n = NewNode(s, id);
    n.parent = parent_node;
    return;
  }
  ++counts_.element_merged;
  counts_.element_merge_targets += targets.size();
  for (int t : targets)
    MergeSegmentInto(*nodes_[static_cast<size_t>(index[static_cast<size_t>(t)])], s, id);
}

void SceneGraphBuilder::AddFrame(const FrameSegments& frame) {
  const int frame_number = frames_added_++;
  adding_frame_id_ = frame.frame_id;
  auto id_of = [&](size_t i) {
    DetectionId id = frame.segments[i].detection_id;
    if (id.frame < 0) id.frame = frame_number;
    if (id.detection < 0) id.detection = static_cast<int>(i);
    return id;
  };
  std::vector<int> node_of(frame.segments.size(), -1);
  for (size_t i = 0; i < frame.segments.size(); ++i)
    if (frame.segments[i].kind == DetectionKind::kObject)
      node_of[i] = AddObjectSegment(frame.segments[i], id_of(i));
  for (size_t i = 0; i < frame.segments.size(); ++i) {
    const Segment& s = frame.segments[i];
    if (s.kind != DetectionKind::kElement) continue;
    AddElementSegment(s, id_of(i),
                      s.parent_idx >= 0 ? node_of[static_cast<size_t>(s.parent_idx)] : -1);
  }
  if (options_.object_merge.batch_merge_interval_frames > 0 &&
      ++frames_since_batch_ >=
          static_cast<size_t>(options_.object_merge.batch_merge_interval_frames)) {
    BatchMerge();
    frames_since_batch_ = 0;
  }
}

void SceneGraphBuilder::BatchMerge() {
  const auto t0 = Clock::now();
  BatchMergeObjects();
  BatchMergeElements();
  counts_.batch_merge_seconds += Seconds(t0, Clock::now());
}

void SceneGraphBuilder::BatchMergeObjects() {
  std::vector<int> index;
  const std::vector<MergeView> views =
      LiveViews(/*objects=*/true, options_.object_merge.overlap_radius_m, index);
  for (const auto& g : DecideObjectBatchMerge(views, options_.object_merge)) {
    const int into_idx = index[static_cast<size_t>(g[0])];
    Node& into = *nodes_[static_cast<size_t>(into_idx)];
    for (size_t k = 1; k < g.size(); ++k) {
      const int from_idx = index[static_cast<size_t>(g[k])];
      MergeNodeInto(into, *nodes_[static_cast<size_t>(from_idx)]);
      ++counts_.batch_object_merges;
      for (auto& n : nodes_)  // the merged object's elements move to the survivor
        if (n->alive && !n->is_object && n->parent == from_idx) n->parent = into_idx;
    }
    // Denoise the merged cloud (paper: after each merge) with the object DBSCAN.
    Denoise(into);
  }
}

// One physical element can end up in nodes under different parents when its frames disagreed on
// the parent (overlapping object boxes, an object missed in some frames); with
// batch_merge_across_parents such nodes merge too, under the parent ChooseElementSurvivor picks:
// an element has a single parent. Without it (the paper) only element nodes of the same parent
// (orphans with orphans) merge.
void SceneGraphBuilder::BatchMergeElements() {
  std::vector<int> index;
  const std::vector<MergeView> views =
      LiveViews(/*objects=*/false, options_.element_merge.overlap_radius_m, index);
  for (const auto& g : ElementBatchGroups(views, index)) {
    std::vector<ElementGroupMember> members;
    for (int m : g) {
      const Node& n = *nodes_[static_cast<size_t>(index[static_cast<size_t>(m)])];
      members.push_back({n.parent, n.num_detections()});
    }
    const size_t survivor = static_cast<size_t>(g[ChooseElementSurvivor(members)]);
    Node& into = *nodes_[static_cast<size_t>(index[survivor])];
    for (int m : g) {
      Node& from = *nodes_[static_cast<size_t>(index[static_cast<size_t>(m)])];
      if (static_cast<size_t>(m) == survivor || !from.alive) continue;
      MergeNodeInto(into, from);
      ++counts_.batch_element_merges;
    }
  }
}

std::vector<std::vector<int>> SceneGraphBuilder::ElementBatchGroups(
    const std::vector<MergeView>& views, const std::vector<int>& index) const {
  if (options_.element_merge.batch_merge_across_parents)
    return DecideElementBatchMerge(views, options_.element_merge);
  std::map<int, std::vector<int>> by_parent;  // parent node -> positions, ascending
  for (size_t m = 0; m < index.size(); ++m)
    by_parent[nodes_[static_cast<size_t>(index[m])]->parent].push_back(static_cast<int>(m));
  std::vector<std::vector<int>> groups;  // positions in `index`
  for (const auto& [parent, members] : by_parent) {
    if (members.size() < 2) continue;
    std::vector<MergeView> sub;
    for (int m : members) sub.push_back(views[static_cast<size_t>(m)]);
    for (auto g : DecideElementBatchMerge(sub, options_.element_merge)) {
      for (int& m : g) m = members[static_cast<size_t>(m)];
      groups.push_back(std::move(g));
    }
  }
  return groups;
}

SceneGraph SceneGraphBuilder::Finish(const std::string& scene_id, const ElementNamer* namer,
                                     const RelationProposer* relations) {
  BatchMerge();
  FilterRareNodes();
  RemoveElementOutliers();
  SceneGraph graph = EmitNodes(scene_id);
  NameElements(graph, namer);
  AddEdges(graph, relations);
  CountGraph(graph);
  nodes_.clear();
  object_boxes_.Clear();
  element_boxes_.Clear();
  return graph;
}

// theta_num: drop rarely seen nodes; elements of a dropped object become orphans.
void SceneGraphBuilder::FilterRareNodes() {
  for (const auto& n : nodes_)
    if (n->alive) (n->is_object ? counts_.objects_before_filter : counts_.elements_before_filter)++;
  const int min_det = options_.node_filter.min_detections;
  for (size_t i = 0; i < nodes_.size(); ++i) {
    Node& n = *nodes_[i];
    if (!n.alive || !n.is_object || n.num_detections() >= min_det) continue;
    n.alive = false;
    for (auto& e : nodes_)
      if (e->parent == static_cast<int>(i)) e->parent = -1;
  }
  for (auto& n : nodes_)
    if (n->alive && !n->is_object && n->num_detections() < min_det) n->alive = false;
  for (const auto& n : nodes_)
    if (n->alive)
      (n->is_object ? counts_.objects_after_min_detections
                    : counts_.elements_after_min_detections)++;
}

// Radius then statistical outlier removal on element nodes; an element left without points goes.
// A node's filters read only its own points, so the nodes are filtered in parallel, then counted
// and touched in node order.
void SceneGraphBuilder::RemoveElementOutliers() {
  const NodeFilterOptions& nf = options_.node_filter;
  std::vector<Node*> elements;
  for (auto& n : nodes_)
    if (n->alive && !n->is_object) elements.push_back(n.get());
  std::vector<Points> kept(elements.size());
  tbb::parallel_for(size_t{0}, elements.size(), [&](size_t i) {
    const Points& points = elements[i]->points;
    Points out = nf.radius_outlier_min_neighbors > 0
                     ? RemoveRadiusOutliers(points, nf.radius_outlier_radius_m,
                                            static_cast<size_t>(nf.radius_outlier_min_neighbors))
                     : points;
    if (nf.statistical_outlier_neighbors > 0)
      out = RemoveStatisticalOutliers(out, static_cast<size_t>(nf.statistical_outlier_neighbors),
                                      nf.statistical_outlier_std_ratio);
    kept[i] = std::move(out);
  });
  for (size_t i = 0; i < elements.size(); ++i) {
    Node& n = *elements[i];
    counts_.element_points_before_outlier_removal += n.points.size();
    n.points = std::move(kept[i]);
    counts_.element_points_after_outlier_removal += n.points.size();
    if (n.points.empty()) {
      n.alive = false;
      ++counts_.elements_emptied_by_outlier_removal;
    }
    n.Touch();
  }
}

// The live nodes as graph nodes: objects O1.. then elements F1.., each in creation order. Moves
// the nodes' points and features into the graph.
SceneGraph SceneGraphBuilder::EmitNodes(const std::string& scene_id) {
  SceneGraph graph;
  graph.scene_id = scene_id;
  std::map<int, std::string> id_of;
  int next_object = 1, next_element = 1;
  for (const bool objects : {true, false})
    for (size_t i = 0; i < nodes_.size(); ++i) {
      Node& n = *nodes_[i];
      if (!n.alive || n.is_object != objects) continue;
      GraphNode g;
      // Formatted, not "O" + to_string: GCC 12 warns falsely (-Wrestrict) on the inlined copy.
      char id[16];
      std::snprintf(id, sizeof id, "%c%d", n.is_object ? 'O' : 'F',
                    n.is_object ? next_object++ : next_element++);
      g.id = id;
      id_of[static_cast<int>(i)] = g.id;
      g.kind = n.is_object ? NodeKind::kObject : NodeKind::kElement;
      g.label = MajorityLabel(n.votes);
      if (!n.is_object) {
        g.affordance = FindAffordance(g.label);
        if (n.parent >= 0 && id_of.count(n.parent)) g.parent_id = id_of[n.parent];
      }
      g.center_m = Mean(n.points);
      g.bbox_m = Bounds(n.points);
      g.num_detections = n.num_detections();  // distinct detections
      g.confidence = n.num_detections() > 0 ? n.score_sum / n.num_detections() : 0.0;
      g.points_m = std::move(n.points);
      g.feature = std::move(n.feature);
      g.label_votes = n.votes;
      g.sources.reserve(n.detections.size());
      for (const Node::Record& r : n.detections) g.sources.push_back(r.source);
      graph.AddNode(std::move(g));
    }
  return graph;
}

// Contextual element names: `namer`, or the rules when null.
void SceneGraphBuilder::NameElements(SceneGraph& graph, const ElementNamer* namer) const {
  const RuleElementNamer rules(options_.relations.up_axis);
  const auto names = (namer ? namer : &rules)->Name(graph);
  for (auto& g : graph.mutable_nodes())
    if (g.kind == NodeKind::kElement && names.count(g.id)) g.label = names.at(g.id);
}

// The spatial relations: the proposer's with relations.use_vlm (the paper's VLM vote), else
// geometric ones. The has_part edges follow from the parents EmitNodes set.
void SceneGraphBuilder::AddEdges(SceneGraph& graph, const RelationProposer* relations) const {
  if (!options_.relations.use_vlm) {
    for (auto& e : GeometricRelations(graph, options_.relations)) graph.AddEdge(std::move(e));
    return;
  }
  if (!relations)  // an option that cannot act is an error, not a silent no-op
    ThrowConfig("relations.use_vlm", "no VLM relation proposer is configured", "true",
                "set relations.use_vlm=false: relations come from geometry");
  for (auto& e : relations->Propose(graph)) graph.AddEdge(std::move(e));
}

void SceneGraphBuilder::CountGraph(const SceneGraph& graph) {
  for (const auto& g : graph.nodes()) {
    if (g.kind == NodeKind::kObject)
      ++counts_.objects_final;
    else {
      ++counts_.elements_final;
      if (g.parent_id.empty()) ++counts_.orphan_elements_final;
    }
  }
  counts_.has_part_edges += graph.has_part_edges().size();
  counts_.spatial_edges += graph.spatial_edges().size();
}

// ---------------------------------------------------------------------------------------------
// Whole sequence

namespace {

// Every frame_stride-th frame, at most max_frames.
std::vector<size_t> SelectFrames(const io::Sequence& sequence, const BuildSettings& settings) {
  if (settings.frame_stride < 1)
    throw Error(ErrorKind::kConfig, {}, "build.frame_stride must be >= 1",
                std::to_string(settings.frame_stride));
  std::vector<size_t> frame_idx;
  for (size_t i = 0; i < sequence.size(); i += static_cast<size_t>(settings.frame_stride)) {
    if (settings.max_frames > 0 && frame_idx.size() >= settings.max_frames) break;
    frame_idx.push_back(i);
  }
  return frame_idx;
}

// Adds one processed frame's counts to the report.
void CountFrame(const FrameSegments& f, BuildReport& report) {
  report.detections += f.filter;
  report.elements_associated += f.elements_associated;
  report.elements_orphan += f.elements_orphan;
  report.elements_orphan_discarded += f.elements_orphan_discarded;
  for (const auto& [why, n] : f.lift_failures) report.lift_failures[why] += n;
  ++report.frames_used;
}

// The report's header: what is built from what, before any frame.
BuildReport StartReport(const io::Sequence& sequence, const detect::DetectionSource& source,
                        const BuildSettings& settings, size_t frames_selected) {
  BuildReport report;
  report.scene_id = settings.scene_id;
  report.sequence = sequence.name();
  report.source = source.name();
  report.frames_in_sequence = sequence.size();
  report.skipped = sequence.skipped();
  report.threads = static_cast<int>(std::min<size_t>(
      static_cast<size_t>(tbb::this_task_arena::max_concurrency()),
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  report.frames_selected = frames_selected;
  return report;
}

// CPU time of the per-frame stages, summed over the threads.
struct StageNanoseconds {
  std::atomic<int64_t> load{0}, detect{0}, lift{0};
};

// One frame through load, detect and lift, or why it was skipped.
struct ProcessedFrame {
  std::optional<FrameSegments> segments;
  std::optional<SkippedFrame> failed;
};

ProcessedFrame LoadDetectLift(const io::Sequence& sequence, const detect::DetectionSource& source,
                              const BuilderOptions& options, const BuildSettings& settings,
                              size_t idx, int frame_order, StageNanoseconds& ns) {
  const auto elapsed = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(b - a).count();
  };
  ProcessedFrame out;
  const auto t0 = Clock::now();
  Frame frame;
  try {
    // Lifting reads depth only: colour is decoded when the detector looks at it.
    frame = source.NeedsColor() ? sequence.Load(idx) : sequence.LoadWithoutColor(idx);
  } catch (const Error& e) {
    const FrameInfo& info = sequence.info(idx);
    out.failed = SkippedFrame{info.frame_id, info.rgb_path, std::string("unreadable: ") + e.what()};
    return out;
  }
  const auto t1 = Clock::now();
  const FrameDetections dets = source.Detect(frame, idx);
  const auto t2 = Clock::now();
  out.segments =
      ProcessFrame(frame, dets, options, settings.segmenter, frame_order, settings.lift_memo);
  const auto t3 = Clock::now();
  ns.load += elapsed(t0, t1);
  ns.detect += elapsed(t1, t2);
  ns.lift += elapsed(t2, t3);
  return out;
}

}  // namespace

BuildResult BuildSceneGraph(const io::Sequence& sequence, const detect::DetectionSource& source,
                            const BuilderOptions& options, const BuildSettings& settings) {
  const auto t_start = Clock::now();
  const std::vector<size_t> frame_idx = SelectFrames(sequence, settings);
  BuildResult result;
  result.report = StartReport(sequence, source, settings, frame_idx.size());
  BuildReport& report = result.report;
  std::vector<std::string> ids;
  for (size_t i : frame_idx) ids.push_back(sequence.info(i).frame_id);
  source.CheckFrames(ids);

  SceneGraphBuilder builder(options);
  Progress progress("frames", frame_idx.size());
  StageNanoseconds ns;
  // Merging takes the frames in order, while later ones are lifted; chunk_frames bounds the
  // frames in flight (memory).
  RunInOrderPipeline(
      frame_idx.size(), settings.chunk_frames,
      [&](size_t k) {
        ProcessedFrame f = LoadDetectLift(sequence, source, options, settings, frame_idx[k],
                                          static_cast<int>(k), ns);
        progress.Advance();
        return f;
      },
      [&](ProcessedFrame f) {
        const auto t_merge = Clock::now();
        if (f.failed) {
          LogWarn("skipping frame " + f.failed->frame_id + ": " + f.failed->reason);
          report.skipped.push_back(*f.failed);
        } else {
          CountFrame(*f.segments, report);
          builder.AddFrame(*f.segments);
        }
        report.seconds.merge += Seconds(t_merge, Clock::now());
      });
  const auto t_finish = Clock::now();
  result.graph = builder.Finish(settings.scene_id, settings.namer, settings.relations);
  report.seconds.finish = Seconds(t_finish, Clock::now());
  report.seconds.load = static_cast<double>(ns.load.load()) * 1e-9;
  report.seconds.detect = static_cast<double>(ns.detect.load()) * 1e-9;
  report.seconds.filter_lift = static_cast<double>(ns.lift.load()) * 1e-9;
  report.counts = builder.counts();
  report.wall_seconds = Seconds(t_start, Clock::now());
  return result;
}

}  // namespace fungraph::graph
