#pragma once
// The FunGraph scene-graph builder (paper Sec. III-C): frames -> detections -> filtered and
// associated detections -> lifted 3D segments -> object and element nodes (incremental merging,
// periodic batch merging) -> node filter and outlier removal -> labels and edges.
//
// "Stages compute, then apply": ProcessFrame is a pure function of one frame (run in parallel);
// SceneGraphBuilder applies frames strictly in frame order with the pure decisions of merge.h, so
// the graph is the same for any number of threads.

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/core/scene_graph.h"
#include "fungraph/core/scene_types.h"
#include "fungraph/detect/source.h"
#include "fungraph/graph/detection_filter.h"
#include "fungraph/graph/labels.h"
#include "fungraph/graph/lifting.h"
#include "fungraph/graph/merge.h"
#include "fungraph/graph/options.h"
#include "fungraph/graph/relations.h"
#include "fungraph/io/sequence.h"

namespace fungraph::graph {

// One frame after filtering, association and lifting.
struct FrameSegments {
  std::string frame_id;
  std::vector<Segment> segments;  // objects and elements; element parent_idx index this vector
  FilterCounts filter;
  size_t elements_associated = 0, elements_orphan = 0;
  size_t elements_orphan_discarded = 0;  // orphans dropped (association.keep_orphan_elements off)
  std::map<std::string, size_t> lift_failures;  // LiftOutcomeName -> count
};

// Filter + associate + lift one frame's detections. `detections` must belong to `frame`
// (same frame_id, boxes in its rgb pixels); throws kBadInput naming the frame otherwise.
// `frame_position` (the frame's position in the build) becomes the frame part of every
// segment's detection_id (-1: left to SceneGraphBuilder::AddFrame). With `lift_memo`, lift
// results are taken from it or added to it (lifting.h; same graph either way).
FrameSegments ProcessFrame(const Frame& frame, const FrameDetections& detections,
                           const BuilderOptions& options, const BoxSegmenter& segmenter = {},
                           int frame_position = -1, LiftMemo* lift_memo = nullptr);

struct BuildCounts {
  size_t segments_objects = 0, segments_elements = 0;
  size_t object_new = 0, object_merged = 0;
  size_t element_new = 0, element_merged = 0, element_merge_targets = 0;
  size_t batch_object_merges = 0, batch_element_merges = 0;
  size_t objects_before_filter = 0, elements_before_filter = 0;
  size_t objects_after_min_detections = 0, elements_after_min_detections = 0;
  size_t elements_emptied_by_outlier_removal = 0;
  size_t element_points_before_outlier_removal = 0, element_points_after_outlier_removal = 0;
  size_t objects_final = 0, elements_final = 0, orphan_elements_final = 0;
  size_t has_part_edges = 0, spatial_edges = 0;
  double batch_merge_seconds = 0;  // part of the merge stage
};

class SceneGraphBuilder {
 public:
  explicit SceneGraphBuilder(BuilderOptions options);
  ~SceneGraphBuilder();
  SceneGraphBuilder(const SceneGraphBuilder&) = delete;
  SceneGraphBuilder& operator=(const SceneGraphBuilder&) = delete;

  // Merges one frame's segments into the nodes. Call in frame order.
  void AddFrame(const FrameSegments& frame);
  // Batch merge of nodes with each other: BatchMergeObjects, then BatchMergeElements.
  void BatchMerge();
  // The final stages: BatchMerge -> FilterRareNodes -> RemoveElementOutliers -> EmitNodes
  // (majority labels and parents, which give the has_part edges) -> NameElements (`namer`; rules
  // when null) -> AddEdges (geometric relations, or with relations.use_vlm those of `relations`,
  // which must be given).
  SceneGraph Finish(const std::string& scene_id, const ElementNamer* namer = nullptr,
                    const RelationProposer* relations = nullptr);

  const BuildCounts& counts() const { return counts_; }
  size_t num_live_nodes() const;

 private:
  struct Node;
  struct DetectionRecord;
  // What a node keeps of one merged detection of the frame being added.
  DetectionRecord RecordOf(const Segment& s, DetectionId id) const;
  Node& NewNode(const Segment& s, DetectionId id);
  void MergeSegmentInto(Node& n, const Segment& s, DetectionId id);
  void MergeNodeInto(Node& into, Node& from);
  void Denoise(Node& n) const;  // keeps the largest DBSCAN cluster (lifting eps of its kind)
  int AddObjectSegment(const Segment& s, DetectionId id);
  void AddElementSegment(const Segment& s, DetectionId id, int parent_node);
  // Views of the live object (or element) nodes; `index` gets their node indices.
  std::vector<MergeView> LiveViews(bool objects, double radius_m, std::vector<int>& index) const;
  void BatchMergeObjects();
  void BatchMergeElements();
  // Groups of positions in `views` to merge: across parents, or within each parent.
  std::vector<std::vector<int>> ElementBatchGroups(const std::vector<MergeView>& views,
                                                   const std::vector<int>& index) const;
  void FilterRareNodes();
  void RemoveElementOutliers();
  SceneGraph EmitNodes(const std::string& scene_id);
  void NameElements(SceneGraph& graph, const ElementNamer* namer) const;
  void AddEdges(SceneGraph& graph, const RelationProposer* relations) const;
  void CountGraph(const SceneGraph& graph);  // the final node and edge counts

  BuilderOptions options_;
  std::vector<std::unique_ptr<Node>> nodes_;
  NodeBoxIndex object_boxes_, element_boxes_;  // boxes of the live nodes (Node::Touch)
  std::vector<int> near_nodes_;                // query scratch
  size_t frames_since_batch_ = 0;
  int frames_added_ = 0;         // numbers frames whose segments carry no frame position
  std::string adding_frame_id_;  // frame_id of the frame AddFrame is merging
  BuildCounts counts_;
};

struct BuildSettings {
  std::string scene_id;
  int frame_stride = 1;     // use every n-th frame
  size_t max_frames = 0;    // 0 = all
  size_t chunk_frames = 8;  // frames in flight: lifted in parallel, merged in order meanwhile
  BoxSegmenter segmenter;   // masks for detections without one (empty: whole box)
  // Lift results shared by builds of the same detections, lifting options and segmenter (a
  // threshold sweep); null: lift every detection.
  LiftMemo* lift_memo = nullptr;
  const ElementNamer* namer = nullptr;
  const RelationProposer* relations = nullptr;
};

struct StageSeconds {
  double load = 0, detect = 0, filter_lift = 0, merge = 0, finish = 0;
};

struct BuildReport {
  std::string scene_id, sequence, source;
  size_t frames_in_sequence = 0, frames_selected = 0, frames_used = 0;
  std::vector<SkippedFrame> skipped;  // by the reader (no pose/depth) and unreadable at load
  FilterCounts detections;
  size_t elements_associated = 0, elements_orphan = 0, elements_orphan_discarded = 0;
  std::map<std::string, size_t> lift_failures;
  BuildCounts counts;
  StageSeconds seconds;  // summed over threads for load/detect/filter_lift
  double wall_seconds = 0;
  int threads = 1;
};

struct BuildResult {
  SceneGraph graph;
  BuildReport report;
};

// The whole pipeline over a sequence with a detection source.
BuildResult BuildSceneGraph(const io::Sequence& sequence, const detect::DetectionSource& source,
                            const BuilderOptions& options, const BuildSettings& settings);

}  // namespace fungraph::graph
