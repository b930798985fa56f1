// The builder on hand-made segments, and the whole pipeline on generated synthetic scenes with
// the oracle detector: element segmentation quality, parent links, determinism, noise, bad input.
#include "fungraph/graph/builder.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/detect/detections_io.h"
#include "fungraph/detect/file_source.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/graph/build_io.h"
#include "fungraph/graph/hierarchy.h"
#include "fungraph/io/files.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"
#include "fungraph/synth/generate.h"
#include "support/test_support.h"

namespace fungraph::graph {
namespace {

namespace fs = std::filesystem;
using V = Eigen::Vector3d;

// A 10 x 10 cm patch of points 1 cm apart, shifted by `offset`.
Points Patch(V offset, double size = 0.1, double step = 0.01) {
  Points p;
  for (double x = 0; x < size - 1e-9; x += step)
    for (double y = 0; y < size - 1e-9; y += step) p.push_back(offset + V(x, y, 0));
  return p;
}

Segment Seg(DetectionKind kind, const std::string& label, Points pts, int parent = -1) {
  Segment s;
  s.kind = kind;
  s.label = label;
  if (kind == DetectionKind::kElement) s.affordance = FindAffordance(label);
  s.score = 0.8;
  s.points_m = std::move(pts);
  s.parent_idx = parent;
  return s;
}

BuilderOptions LooseOptions() {
  BuilderOptions o;
  o.node_filter.radius_outlier_min_neighbors = 0;
  o.node_filter.statistical_outlier_neighbors = 0;
  o.object_merge.batch_merge_interval_frames = 0;
  return o;
}

TEST(Builder, MergesRepeatedViewsAndFiltersRareNodes) {
  SceneGraphBuilder b(LooseOptions());
  for (int f = 0; f < 3; ++f) {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    frame.segments.push_back(
        Seg(DetectionKind::kElement, "hook_pull", Patch(V(0.3, 0.3, 0), 0.1, 0.005), 0));
    if (f == 0)
      frame.segments.push_back(
          Seg(DetectionKind::kObject, "table", Patch(V(5, 0, 0))));  // seen once
    if (f < 2)
      frame.segments.push_back(
          Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    b.AddFrame(frame);
  }
  const SceneGraph g = b.Finish("s");
  EXPECT_EQ(b.counts().objects_before_filter, 2u);  // cabinet + table
  EXPECT_EQ(b.counts().object_new, 2u);
  ASSERT_EQ(g.nodes().size(), 2u);  // the table (1 detection < 3) is gone
  EXPECT_EQ(g.nodes()[0].id, "O1");
  EXPECT_EQ(g.nodes()[0].label, "cabinet");
  EXPECT_EQ(g.nodes()[0].num_detections, 5);
  EXPECT_EQ(g.nodes()[0].points_m.size(), 2500u);  // same points each time: nothing added
  EXPECT_EQ(g.nodes()[1].id, "F1");
  EXPECT_EQ(g.nodes()[1].parent_id, "O1");
  EXPECT_EQ(g.nodes()[1].affordance, Affordance::kHookPull);
  EXPECT_EQ(g.nodes()[1].label, "cabinet handle");
  EXPECT_EQ(g.nodes()[1].num_detections, 3);
  EXPECT_NEAR(g.nodes()[1].confidence, 0.8, 1e-12);
  EXPECT_TRUE(CheckHierarchy(g).empty());
  ASSERT_EQ(g.edges().size(), 1u);
  EXPECT_EQ(g.edges()[0].relation, EdgeKind::kHasPart);
}

TEST(Builder, MajorityLabelAndOrphansAndElementMultiMerge) {
  BuilderOptions o = LooseOptions();
  o.node_filter.min_detections = 1;
  SceneGraphBuilder b(o);
  const std::vector<std::string> labels = {"cabinet", "cabinet", "dresser"};
  for (const auto& label : labels) {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, label, Patch(V(0, 0, 0), 1.0, 0.02)));
    b.AddFrame(frame);
  }
  // "dresser" fails label agreement, so it is its own node.
  // Two separate element nodes, then one segment covering both: it joins both.
  for (double x : {0.2, 0.5}) {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    frame.segments.push_back(
        Seg(DetectionKind::kElement, "rotate", Patch(V(x, 0.2, 0), 0.05, 0.005), 0));
    b.AddFrame(frame);
  }
  {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    Points both = Patch(V(0.2, 0.2, 0), 0.05, 0.005);
    const Points right = Patch(V(0.5, 0.2, 0), 0.05, 0.005);
    both.insert(both.end(), right.begin(), right.end());
    frame.segments.push_back(Seg(DetectionKind::kElement, "rotate", both, 0));
    // An orphan switch far away.
    frame.segments.push_back(
        Seg(DetectionKind::kElement, "tip_push", Patch(V(3, 3, 1), 0.05, 0.005)));
    b.AddFrame(frame);
  }
  EXPECT_EQ(b.counts().element_merge_targets, 2u);
  const SceneGraph g = b.Finish("s");
  std::map<std::string, const GraphNode*> by_label;
  for (const auto& n : g.nodes()) by_label[n.label] = &n;
  ASSERT_TRUE(by_label.count("cabinet"));
  ASSERT_TRUE(by_label.count("dresser"));
  EXPECT_EQ(by_label["cabinet"]->num_detections, 5);
  ASSERT_TRUE(by_label.count("light switch"));
  EXPECT_TRUE(by_label["light switch"]->parent_id.empty());
  // The covering segment joined both knob nodes (2 targets); each then holds both patches, so
  // the final batch merge fuses them (the paper's reason for joining every passing node: partial
  // views later merge). Three distinct detections: the shared one counts once.
  size_t knobs = 0;
  for (const auto& n : g.nodes())
    if (n.label == "cabinet knob") {
      ++knobs;
      EXPECT_EQ(n.num_detections, 3);
      EXPECT_EQ(n.parent_id, by_label["cabinet"]->id);
    }
  EXPECT_EQ(knobs, 1u);
  EXPECT_EQ(b.counts().batch_element_merges, 1u);
  EXPECT_TRUE(CheckHierarchy(g).empty());
}

TEST(Builder, BatchMergeFusesNodesThatGrewTogether) {
  BuilderOptions o = LooseOptions();
  o.node_filter.min_detections = 1;
  o.object_merge.min_geometric_similarity = 0.9;
  SceneGraphBuilder b(o);
  // Two halves that do not pass 0.9 against each other at first...
  FrameSegments f1, f2, f3;
  f1.segments.push_back(Seg(DetectionKind::kObject, "bed", Patch(V(0, 0, 0), 1.0, 0.02)));
  f2.segments.push_back(Seg(DetectionKind::kObject, "bed", Patch(V(0.5, 0, 0), 1.0, 0.02)));
  b.AddFrame(f1);
  b.AddFrame(f2);
  EXPECT_EQ(b.num_live_nodes(), 2u);
  // ...then the second grows to cover the first: the batch merge fuses them.
  f3.segments.push_back(Seg(DetectionKind::kObject, "bed", Patch(V(0.0, 0, 0), 1.5, 0.02)));
  b.AddFrame(f3);
  b.BatchMerge();
  EXPECT_EQ(b.num_live_nodes(), 1u);
  EXPECT_GE(b.counts().batch_object_merges, 1u);
}

TEST(Builder, BatchMergeJoinsOneElementSplitOverTwoParents) {
  // One knob associated with the cabinet in three frames and with the wall in one (overlapping
  // boxes): two element nodes under different parents, fused by the batch merge under the parent
  // most detections chose.
  BuilderOptions o = LooseOptions();
  o.node_filter.min_detections = 1;
  SceneGraphBuilder b(o);
  for (int f = 0; f < 4; ++f) {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, "wall", Patch(V(0, 0, 0.3), 2.0, 0.05)));
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    frame.segments.push_back(Seg(DetectionKind::kElement, "pinch_pull",
                                 Patch(V(0.3, 0.3, 0.01), 0.05, 0.005), f == 0 ? 0 : 1));
    b.AddFrame(frame);
  }
  EXPECT_EQ(b.counts().element_new, 2u);
  const SceneGraph g = b.Finish("s");
  std::vector<const GraphNode*> knobs;
  std::string cabinet_id;
  for (const auto& n : g.nodes()) {
    if (n.kind == NodeKind::kElement) knobs.push_back(&n);
    if (n.label == "cabinet") cabinet_id = n.id;
  }
  ASSERT_EQ(knobs.size(), 1u);
  EXPECT_EQ(knobs[0]->parent_id, cabinet_id);
  EXPECT_EQ(knobs[0]->num_detections, 4);
  EXPECT_TRUE(CheckHierarchy(g).empty());
}

TEST(Builder, ThetaNumCountsASegmentSharedByTwoMergedNodesOnce) {
  // Frame 1: a knob at x = 0.2 (score 0.6); frame 2: a knob at x = 0.5 (score 0.8); frame 3: one
  // segment covering both (score 1.0) joins both nodes, which then hold the same points and merge
  // in the final batch merge. Distinct detections: {1, 3} + {2, 3} = {1, 2, 3}: 3 (not 4), the
  // confidence (0.6 + 0.8 + 1.0) / 3 = 0.8 (not 3.4 / 4 = 0.85), one vote per detection.
  auto build = [](int min_detections) {
    BuilderOptions o = LooseOptions();
    o.node_filter.min_detections = min_detections;
    SceneGraphBuilder b(o);
    const double scores[] = {0.6, 0.8, 1.0};
    for (int f = 0; f < 4; ++f) {  // the cabinet is seen 4 times: it always passes theta_num
      FrameSegments frame;
      frame.segments.push_back(
          Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
      Points knob;
      if (f == 0 || f == 2) knob = Patch(V(0.2, 0.2, 0), 0.05, 0.005);
      if (f == 1 || f == 2) {
        const Points right = Patch(V(0.5, 0.2, 0), 0.05, 0.005);
        knob.insert(knob.end(), right.begin(), right.end());
      }
      if (!knob.empty()) {
        frame.segments.push_back(Seg(DetectionKind::kElement, "rotate", knob, 0));
        frame.segments.back().score = scores[f];
      }
      b.AddFrame(frame);
    }
    EXPECT_EQ(b.counts().element_merge_targets, 2u);
    SceneGraph g = b.Finish("s");
    EXPECT_EQ(b.counts().batch_element_merges, 1u);
    return g;
  };
  const SceneGraph g3 = build(3);
  std::vector<const GraphNode*> knobs;
  for (const auto& n : g3.nodes())
    if (n.kind == NodeKind::kElement) knobs.push_back(&n);
  ASSERT_EQ(knobs.size(), 1u);
  EXPECT_EQ(knobs[0]->num_detections, 3);
  EXPECT_NEAR(knobs[0]->confidence, 0.8, 1e-12);
  EXPECT_EQ(knobs[0]->label_votes, (std::map<std::string, int>{{"rotate", 3}}));
  // theta_num 4: three distinct detections are too few (the per-segment count, 4, passed).
  const SceneGraph g4 = build(4);
  for (const auto& n : g4.nodes()) EXPECT_NE(n.kind, NodeKind::kElement) << n.id;
  EXPECT_EQ(g4.nodes().size(), 1u);
}

TEST(Builder, ExplicitDetectionIdsIdentifyTheSameDetection) {
  // Two frames whose segments carry the same detection id (the same detection fed twice) count
  // once; unset ids are numbered by AddFrame (frame order, segment index).
  BuilderOptions o = LooseOptions();
  o.node_filter.min_detections = 1;
  SceneGraphBuilder b(o);
  for (int f = 0; f < 2; ++f) {
    FrameSegments frame;
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    frame.segments.back().detection_id = {7, 2};
    frame.segments.push_back(Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
    b.AddFrame(frame);
  }
  const SceneGraph g = b.Finish("s");
  ASSERT_EQ(g.nodes().size(), 1u);
  EXPECT_EQ(g.nodes()[0].num_detections, 3);  // {7, 2}, {0, 1}, {1, 1}
}

TEST(Builder, BatchMergeAcrossParentsIsAnOption) {
  // The knob of BatchMergeJoinsOneElementSplitOverTwoParents: under the wall in frame 0, under
  // the cabinet in frames 1-3. The paper merges element nodes of the same parent only: two nodes.
  for (bool across : {true, false}) {
    BuilderOptions o = LooseOptions();
    o.node_filter.min_detections = 1;
    o.element_merge.batch_merge_across_parents = across;
    SceneGraphBuilder b(o);
    for (int f = 0; f < 4; ++f) {
      FrameSegments frame;
      frame.segments.push_back(Seg(DetectionKind::kObject, "wall", Patch(V(0, 0, 0.3), 2.0, 0.05)));
      frame.segments.push_back(
          Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
      frame.segments.push_back(Seg(DetectionKind::kElement, "pinch_pull",
                                   Patch(V(0.3, 0.3, 0.01), 0.05, 0.005), f == 0 ? 0 : 1));
      b.AddFrame(frame);
    }
    const SceneGraph g = b.Finish("s");
    std::map<std::string, std::string> label_of;
    for (const auto& n : g.nodes()) label_of[n.id] = n.label;
    std::map<std::string, int> detections_by_parent;
    for (const auto& n : g.nodes())
      if (n.kind == NodeKind::kElement)
        detections_by_parent[label_of[n.parent_id]] += n.num_detections;
    if (across)
      EXPECT_EQ(detections_by_parent, (std::map<std::string, int>{{"cabinet", 4}}));
    else
      EXPECT_EQ(detections_by_parent, (std::map<std::string, int>{{"cabinet", 3}, {"wall", 1}}));
    EXPECT_EQ(b.counts().batch_element_merges, across ? 1u : 0u);
    // (Without it, the wall's knob node lies 29 cm in front of the wall: not local.)
    if (across) {
      EXPECT_TRUE(CheckHierarchy(g).empty());
    }
  }
}

TEST(Builder, OrphanSegmentsJoinAnyParentsElementsOnlyWhenAsked) {
  // Frames 0-1: the cabinet and its knob; frame 2: the same knob without a parent (its object was
  // missed). Joining any parent: the knob node takes it (1 element node, 3 detections). Orphan
  // nodes only: a new orphan node, which (same-parent batch merging) stays apart.
  for (bool any : {true, false}) {
    BuilderOptions o = LooseOptions();
    o.node_filter.min_detections = 1;
    o.element_merge.orphans_join_any_parent = any;
    o.element_merge.batch_merge_across_parents = false;
    SceneGraphBuilder b(o);
    for (int f = 0; f < 3; ++f) {
      FrameSegments frame;
      if (f < 2)
        frame.segments.push_back(
            Seg(DetectionKind::kObject, "cabinet", Patch(V(0, 0, 0), 1.0, 0.02)));
      frame.segments.push_back(Seg(DetectionKind::kElement, "pinch_pull",
                                   Patch(V(0.3, 0.3, 0.01), 0.05, 0.005), f < 2 ? 0 : -1));
      b.AddFrame(frame);
    }
    EXPECT_EQ(b.counts().element_new, any ? 1u : 2u);
    const SceneGraph g = b.Finish("s");
    std::vector<std::pair<bool, int>> elements;  // (has parent, detections)
    for (const auto& n : g.nodes())
      if (n.kind == NodeKind::kElement)
        elements.emplace_back(!n.parent_id.empty(), n.num_detections);
    if (any)
      EXPECT_EQ(elements, (std::vector<std::pair<bool, int>>{{true, 3}}));
    else
      EXPECT_EQ(elements, (std::vector<std::pair<bool, int>>{{true, 2}, {false, 1}}));
  }
}

TEST(Builder, DenoiseEveryMergeKeepsTheLargestCluster) {
  // An element node (100 points) merges a segment holding the same patch plus a 16-point blob
  // 0.5 m away: S = overlap(node, segment) = 1. Without denoising the node keeps the blob
  // (100 + 16 points); with it, DBSCAN (eps 2 cm, 10 points) keeps the patch: 100 points.
  // Likewise an object (2500 points) with a 25-point blob 3 m away: 2525 or 2500.
  for (bool denoise : {false, true}) {
    BuilderOptions o = LooseOptions();
    o.node_filter.min_detections = 1;
    o.element_merge.denoise_every_merge = denoise;
    o.object_merge.denoise_every_merge = denoise;
    SceneGraphBuilder b(o);
    const Points cabinet = Patch(V(0, 0, 0), 1.0, 0.02), knob = Patch(V(0.2, 0.2, 0), 0.05, 0.005);
    FrameSegments f1, f2;
    f1.segments.push_back(Seg(DetectionKind::kObject, "cabinet", cabinet));
    f1.segments.push_back(Seg(DetectionKind::kElement, "rotate", knob, 0));
    Points cabinet_blob = cabinet, knob_blob = knob;
    for (const V& p : Patch(V(3, 0, 0), 0.1, 0.02)) cabinet_blob.push_back(p);
    for (const V& p : Patch(V(0.7, 0.2, 0), 0.02, 0.005)) knob_blob.push_back(p);
    f2.segments.push_back(Seg(DetectionKind::kObject, "cabinet", cabinet_blob));
    f2.segments.push_back(Seg(DetectionKind::kElement, "rotate", knob_blob, 0));
    b.AddFrame(f1);
    b.AddFrame(f2);
    const SceneGraph g = b.Finish("s");
    ASSERT_EQ(g.nodes().size(), 2u);
    EXPECT_EQ(g.nodes()[0].points_m.size(), denoise ? 2500u : 2525u);
    EXPECT_EQ(g.nodes()[1].points_m.size(), denoise ? 100u : 116u);
    EXPECT_EQ(g.nodes()[1].num_detections, 2);
  }
}

// A 100 x 80 camera at the origin looking at a plane 2 m away (pixels 4 cm apart), for
// ProcessFrame.
Frame PlaneFrame() {
  Frame f;
  f.info.frame_id = "1.000";
  f.info.intrinsics = {100, 80, 50, 50, 49.5, 39.5};
  f.info.world_from_cam = Eigen::Isometry3d::Identity();
  f.depth_m = cv::Mat(80, 100, CV_32FC1, cv::Scalar(2.0f));
  return f;
}

Detection Det(DetectionKind kind, const std::string& label, double score, Box2d box) {
  Detection d;
  d.kind = kind;
  d.label = label;
  d.score = score;
  d.box_px = box;
  return d;
}

BuilderOptions PlaneOptions() {
  BuilderOptions o;
  o.lifting.object_voxel_m = 0;
  o.lifting.object_pixel_stride = 1;
  o.lifting.min_points = 1;
  o.lifting.dbscan_min_points = 1;
  o.lifting.object_dbscan_eps_m = o.lifting.element_dbscan_eps_m = 0.1;
  return o;
}

TEST(Builder, ProcessFrameIdsSegmentsAndDiscardsOrphansWhenAsked) {
  FrameDetections d;
  d.frame_id = "1.000";
  d.detections = {
      Det(DetectionKind::kObject, "cabinet", 0.2, {0, 0, 50, 40}),    // 0: below theta_bbox
      Det(DetectionKind::kElement, "rotate", 0.9, {80, 60, 90, 70}),  // 1: in no object box
      Det(DetectionKind::kObject, "cabinet", 0.9, {0, 0, 50, 40}),    // 2
      Det(DetectionKind::kElement, "rotate", 0.9, {10, 10, 20, 20}),  // 3: inside 2
  };
  BuilderOptions o = PlaneOptions();
  FrameSegments kept = ProcessFrame(PlaneFrame(), d, o, {}, 7);
  ASSERT_EQ(kept.segments.size(), 3u);
  EXPECT_EQ(kept.segments[0].detection_id, (DetectionId{7, 1}));
  EXPECT_EQ(kept.segments[0].parent_idx, -1);
  EXPECT_EQ(kept.segments[1].detection_id, (DetectionId{7, 2}));
  EXPECT_EQ(kept.segments[2].detection_id, (DetectionId{7, 3}));
  EXPECT_EQ(kept.segments[2].parent_idx, 1);
  EXPECT_EQ(kept.elements_orphan, 1u);
  EXPECT_EQ(kept.elements_orphan_discarded, 0u);
  o.association.keep_orphan_elements = false;  // the method text (Sec. III-C)
  const FrameSegments paper = ProcessFrame(PlaneFrame(), d, o, {}, 7);
  ASSERT_EQ(paper.segments.size(), 2u);
  EXPECT_EQ(paper.segments[0].detection_id, (DetectionId{7, 2}));
  EXPECT_EQ(paper.segments[1].detection_id, (DetectionId{7, 3}));
  EXPECT_EQ(paper.segments[1].parent_idx, 0);  // re-indexed after the orphan went
  EXPECT_EQ(paper.elements_orphan, 1u);
  EXPECT_EQ(paper.elements_orphan_discarded, 1u);
  EXPECT_EQ(paper.elements_associated, 1u);
}

TEST(Builder, ProcessFrameContactRadiusZeroIsThePure2dRule) {
  // The knob's box (pixels 20..29) lies in the oven's box (40 x 40, the smaller: first by the 2D
  // rule) and the unit's (70 x 60). The oven's mask covers only columns 0..9, 40 cm from the
  // knob; the unit's (whole box) covers the knob. Contact (3 cm) picks the unit; 0 the oven.
  FrameDetections d;
  d.frame_id = "1.000";
  Detection oven = Det(DetectionKind::kObject, "oven", 0.9, {0, 0, 40, 40});
  oven.mask = cv::Mat(80, 100, CV_8UC1, cv::Scalar(0));
  oven.mask(cv::Rect(0, 0, 10, 40)).setTo(255);
  d.detections = {oven, Det(DetectionKind::kObject, "kitchen_unit", 0.9, {0, 0, 70, 60}),
                  Det(DetectionKind::kElement, "rotate", 0.9, {20, 20, 30, 30})};
  BuilderOptions o = PlaneOptions();
  const FrameSegments contact = ProcessFrame(PlaneFrame(), d, o);
  ASSERT_EQ(contact.segments.size(), 3u);
  EXPECT_EQ(contact.segments[2].parent_idx, 1);
  o.association.contact_radius_m = 0;
  const FrameSegments plain = ProcessFrame(PlaneFrame(), d, o);
  ASSERT_EQ(plain.segments.size(), 3u);
  EXPECT_EQ(plain.segments[2].parent_idx, 0);
  EXPECT_EQ(plain.elements_orphan, 0u);
}

TEST(Builder, ProcessFrameRejectsDetectionsOfAnotherFrame) {
  Frame frame;
  frame.info.frame_id = "1.000";
  frame.info.intrinsics = {10, 10, 10, 10, 5, 5};
  frame.depth_m = cv::Mat(10, 10, CV_32FC1, cv::Scalar(1.0f));
  FrameDetections d;
  d.frame_id = "2.000";
  try {
    ProcessFrame(frame, d, BuilderOptions{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("2.000"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("1.000"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------------------------
// Synthetic scenes

// Scan vertices a node's points stand for: every scan point within 5 mm (FORMATS.md §3's
// evaluation radius), found by brute force over a coarse bucket grid built here.
class ScanIndex {
 public:
  ScanIndex(const std::vector<V>& scan, double radius_m) : scan_(scan), r_(radius_m) {
    for (uint32_t i = 0; i < scan.size(); ++i) buckets_[Key(scan[i])].push_back(i);
  }
  std::set<uint32_t> Near(const Points& pts) const {
    const double r = r_;
    std::set<uint32_t> out;
    for (const V& p : pts)
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto k = Key(p);
            const auto it =
                buckets_.find({std::get<0>(k) + dx, std::get<1>(k) + dy, std::get<2>(k) + dz});
            if (it == buckets_.end()) continue;
            for (uint32_t i : it->second)
              if ((scan_[i] - p).norm() <= r) out.insert(i);
          }
    return out;
  }

 private:
  using K = std::tuple<int64_t, int64_t, int64_t>;
  K Key(const V& p) const {
    return {static_cast<int64_t>(std::floor(p.x() / r_)),
            static_cast<int64_t>(std::floor(p.y() / r_)),
            static_cast<int64_t>(std::floor(p.z() / r_))};
  }
  const std::vector<V>& scan_;
  double r_;
  std::map<K, std::vector<uint32_t>> buckets_;
};

double IoU(const std::set<uint32_t>& a, const std::set<uint32_t>& b) {
  size_t inter = 0;
  for (uint32_t x : a) inter += b.count(x);
  const size_t uni = a.size() + b.size() - inter;
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
}

struct ElementScores {
  double ap25 = 0;         // mean over classes with GT
  double precision25 = 0;  // element nodes matching a GT element (IoU > 0.25)
  size_t gt = 0, matched = 0, predictions = 0;
  size_t parent_checks = 0, parent_errors = 0;
};

// A small AP25 of our own (the eval module scores graphs properly; this is an independent check):
// per affordance class, predictions by decreasing confidence greedily take the unmatched GT with
// the highest IoU > 0.25; AP = area under the (recall, precision) steps.
ElementScores ScoreElements(const SceneGraph& g, const fs::path& visit) {
  const io::SceneFun3DScene scene(visit);
  const PointCloud scan = scene.ReadLaserScan();
  const SceneAnnotations ann = scene.ReadAnnotations();
  const io::SyntheticGroundTruth gt = io::ReadSyntheticGroundTruth(visit);
  // Elements: 5 mm (the evaluation's radius; element scan points are 5 mm apart). Objects: the
  // tiny preset's coarse 5 cm scan needs a wider radius.
  const ScanIndex index(scan.positions, 0.005), object_index(scan.positions, 0.03);
  ElementScores s;
  std::map<std::string, const Annotation*> by_id;
  for (const auto& a : ann.annotations) by_id[a.annot_id] = &a;
  std::map<std::string, std::set<uint32_t>> node_points;
  for (const auto& n : g.nodes())
    node_points[n.id] = (n.kind == NodeKind::kElement ? index : object_index).Near(n.points_m);
  std::map<int, double> ap;
  std::map<std::string, std::string> matched_node_of_gt;
  for (Affordance cls : AllAffordanceClasses()) {
    std::vector<const Annotation*> gts;
    for (const auto& a : ann.annotations)
      if (a.label == cls && !a.indices.empty()) gts.push_back(&a);
    std::vector<const GraphNode*> preds;
    for (const auto& n : g.nodes())
      if (n.kind == NodeKind::kElement && n.affordance == cls) preds.push_back(&n);
    std::stable_sort(preds.begin(), preds.end(),
                     [](auto* a, auto* b) { return a->confidence > b->confidence; });
    s.predictions += preds.size();
    if (gts.empty()) continue;
    s.gt += gts.size();
    std::vector<bool> used(gts.size(), false);
    double tp = 0, fp = 0, area = 0, last_recall = 0;
    for (const GraphNode* p : preds) {
      int best = -1;
      double best_iou = 0.25;
      for (size_t k = 0; k < gts.size(); ++k) {
        if (used[k]) continue;
        const std::set<uint32_t> gset(gts[k]->indices.begin(), gts[k]->indices.end());
        const double iou = IoU(node_points[p->id], gset);
        if (iou > best_iou) {
          best_iou = iou;
          best = static_cast<int>(k);
        }
      }
      if (best >= 0) {
        used[static_cast<size_t>(best)] = true;
        matched_node_of_gt[gts[static_cast<size_t>(best)]->annot_id] = p->id;
        ++tp;
      } else {
        ++fp;
      }
      const double recall = tp / gts.size(), precision = tp / (tp + fp);
      area += (recall - last_recall) * precision;
      last_recall = recall;
    }
    s.matched += static_cast<size_t>(tp);
    ap[static_cast<int>(cls)] = area;
  }
  double sum = 0;
  for (const auto& [c, v] : ap) sum += v;
  s.ap25 = ap.empty() ? 0 : sum / ap.size();
  s.precision25 = s.predictions ? static_cast<double>(s.matched) / s.predictions : 0.0;
  // Parent links: an element whose GT parent object was detected (an object node covering it with
  // IoU > 0.25) must hang under that node.
  std::map<std::string, std::string> object_node;
  for (const auto& o : gt.objects) {
    const std::set<uint32_t> oset(o.scan_indices.begin(), o.scan_indices.end());
    double best = 0.25;
    for (const auto& n : g.nodes())
      if (n.kind == NodeKind::kObject) {
        const double iou = IoU(node_points[n.id], oset);
        if (iou > best) {
          best = iou;
          object_node[o.object_id] = n.id;
        }
      }
  }
  for (const auto& e : gt.elements) {
    if (e.parent_object_id.empty() || !object_node.count(e.parent_object_id) ||
        !matched_node_of_gt.count(e.annot_id))
      continue;
    // Walls (wall_<n>) are exempt: theta_rarea drops a wall's box in the frames that show its
    // switch or socket (it covers > 70 % of the image), so those stay orphans, as in the paper.
    const std::string& parent = e.parent_object_id;
    if (parent.rfind("wall_", 0) == 0 && std::isdigit(static_cast<unsigned char>(parent[5])))
      continue;
    ++s.parent_checks;
    if (g.get(matched_node_of_gt[e.annot_id]).parent_id != object_node[e.parent_object_id])
      ++s.parent_errors;
  }
  return s;
}

constexpr int kFrames = 40;

class SyntheticBuild : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    synth::SynthOptions o;
    o.preset = "tiny";
    o.frames = kFrames;
    o.size = "960x720";  // theta_area scales with the frame (200 px^2 here); small elements still
                         // need the pixels
    o.lowres = false;
    visit_ = new fs::path(synth::GenerateScene(o, dir_->path()));
    video_ = new std::string(io::SceneFun3DScene(*visit_).video_ids().at(0));
  }
  static void TearDownTestSuite() {
    delete video_;
    delete visit_;
    delete dir_;
  }
  static BuildResult Build(const detect::OracleOptions& oracle, BuilderOptions options = {},
                           int threads = 0, LiftMemo* memo = nullptr) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    threads);
    const io::SceneFun3DScene scene(*visit_);
    const auto sequence = scene.OpenVideo(*video_);
    const detect::OracleDetector source(detect::LoadOracleGroundTruth(*visit_, *video_), oracle,
                                        dataset::ProjectionOptions{});
    BuildSettings settings;
    settings.scene_id = scene.visit_id();
    settings.segmenter = DepthBoxSegmenter({});
    settings.lift_memo = memo;
    return BuildSceneGraph(*sequence, source, options, settings);
  }
  static testing::TempDir* dir_;
  static fs::path* visit_;
  static std::string* video_;
};
testing::TempDir* SyntheticBuild::dir_ = nullptr;
fs::path* SyntheticBuild::visit_ = nullptr;
std::string* SyntheticBuild::video_ = nullptr;

TEST_F(SyntheticBuild, NoiseFreeOracleGivesAccurateElementNodesLinkedToTheirParents) {
  const BuildResult r = Build({});
  const ElementScores s = ScoreElements(r.graph, *visit_);
  std::cout << "noise-free: AP25 " << s.ap25 << ", precision25 " << s.precision25 << ", matched "
            << s.matched << "/" << s.gt << ", " << s.predictions << " element nodes, parent checks "
            << s.parent_checks << "\n"
            << BuildReportJson(r.report).dump(1) << "\n";
  // The tiny preset's short camera path shows only some of its 5 elements in >= theta_num frames
  // with a box >= theta_area (200 px^2 at 960x720), so recall (and with it AP25) is bounded by what
  // the oracle emits; what the lifting controls is that every element node it makes is a real
  // element.
  EXPECT_GE(s.precision25, 0.8);
  EXPECT_GE(s.matched, 2u);
  EXPECT_GE(s.ap25, 0.4);
  EXPECT_EQ(s.parent_errors, 0u);
  EXPECT_TRUE(CheckHierarchy(r.graph).empty()) << CheckHierarchy(r.graph).front();
  EXPECT_EQ(r.report.frames_used, static_cast<size_t>(kFrames));
  EXPECT_GT(r.report.detections.kept, 0u);
  EXPECT_GT(r.report.counts.objects_final, 0u);
}

TEST_F(SyntheticBuild, ByteIdenticalWithOneAndTwoThreads) {
  testing::TempDir out;
  detect::OracleOptions noisy;
  noisy.seed = 3;
  noisy.box_jitter = 0.05;
  noisy.miss_rate = 0.1;
  const BuildResult a = Build(noisy, {}, 1), b = Build(noisy, {}, 2);
  io::WriteSceneGraph(out.path() / "a", a.graph);
  io::WriteSceneGraph(out.path() / "b", b.graph);
  for (const char* f : {io::kGraphJsonName, io::kGraphPointsName, io::kGraphLlmJsonName})
    EXPECT_EQ(testing::ReadText(out.path() / "a" / f), testing::ReadText(out.path() / "b" / f))
        << f;
  EXPECT_EQ(a.report.threads, 1);
}

TEST_F(SyntheticBuild, PaperConfigIsByteIdenticalWithOneAndTwoThreads) {
  testing::TempDir out;
  detect::OracleOptions noisy;
  noisy.seed = 3;
  noisy.box_jitter = 0.05;
  noisy.miss_rate = 0.1;
  Config config = Config::FromFile(testing::SourceDir() / "configs" / "paper.json");
  const BuilderOptions paper = BuilderOptions::FromConfig(config);
  const BuildResult a = Build(noisy, paper, 1), b = Build(noisy, paper, 2);
  io::WriteSceneGraph(out.path() / "a", a.graph);
  io::WriteSceneGraph(out.path() / "b", b.graph);
  for (const char* f : {io::kGraphJsonName, io::kGraphPointsName, io::kGraphLlmJsonName})
    EXPECT_EQ(testing::ReadText(out.path() / "a" / f), testing::ReadText(out.path() / "b" / f))
        << f;
  // No hierarchy assertion here: the paper's 2D-only parent rule (contact_radius_m = 0) can link
  // an element whose lifted points lie outside its parent when boxes are jittered (locality);
  // the tuned config's hierarchy is checked under noise in NoiseDegradesScores... below.
}

// A threshold sweep shares lift results (LiftMemo): the builds that reuse them give the graphs a
// build without the memo gives, byte for byte, at every threshold.
TEST_F(SyntheticBuild, SharedLiftResultsGiveTheSameGraphs) {
  testing::TempDir out;
  detect::OracleOptions noisy;
  noisy.seed = 5;
  noisy.score_min = 0.2;
  noisy.box_jitter = 0.05;
  noisy.false_positives_per_frame = 0.5;
  LiftMemo memo;
  for (double theta : {0.3, 0.6, 0.45}) {
    BuilderOptions o;
    o.filter.min_element_confidence = theta;
    const size_t hits_before = memo.hits();
    const BuildResult with = Build(noisy, o, 0, &memo), without = Build(noisy, o);
    if (theta != 0.3) {
      EXPECT_GT(memo.hits(), hits_before);  // lifted once, at 0.3
    }
    io::WriteSceneGraph(out.path() / "with", with.graph);
    io::WriteSceneGraph(out.path() / "without", without.graph);
    for (const char* f : {io::kGraphJsonName, io::kGraphPointsName})
      EXPECT_EQ(testing::ReadText(out.path() / "with" / f),
                testing::ReadText(out.path() / "without" / f))
          << f << " at theta " << theta;
  }
}

TEST_F(SyntheticBuild, ObjectOnlyGraphsForTheConceptGraphsBaseline) {
  BuilderOptions o;
  o.filter.keep_elements = false;
  const BuildResult r = Build({}, o);
  EXPECT_GT(r.report.detections.elements_dropped, 0u);
  EXPECT_EQ(r.report.counts.segments_elements, 0u);
  EXPECT_GT(r.report.counts.objects_final, 0u);
  for (const auto& n : r.graph.nodes()) EXPECT_EQ(n.kind, NodeKind::kObject) << n.id;
  EXPECT_EQ(BuildReportJson(r.report)["detections"]["elements_dropped"],
            r.report.detections.elements_dropped);
}

TEST_F(SyntheticBuild, NoiseDegradesScoresWithoutBreakingTheHierarchy) {
  const double clean = ScoreElements(Build({}).graph, *visit_).ap25;
  detect::OracleOptions heavy;
  heavy.seed = 5;
  heavy.miss_rate = 0.3;
  heavy.box_jitter = 0.15;
  heavy.mask_morph_sigma_px = 3;
  heavy.label_confusion = 0.2;
  heavy.false_positives_per_frame = 1;
  heavy.score_min = 0.3;
  const BuildResult r = Build(heavy);
  const double noisy = ScoreElements(r.graph, *visit_).ap25;
  std::cout << "AP25 clean " << clean << ", heavy noise " << noisy << "\n";
  EXPECT_LE(noisy, clean + 1e-9);
  EXPECT_GT(r.report.detections.low_confidence, 0u);  // scores below 0.4 were filtered
  EXPECT_TRUE(CheckHierarchy(r.graph).empty());
}

TEST_F(SyntheticBuild, FrameStrideAndDetectionsForUnknownFrames) {
  const io::SceneFun3DScene scene(*visit_);
  const auto sequence = scene.OpenVideo(*video_);
  const detect::OracleDetector oracle(detect::LoadOracleGroundTruth(*visit_, *video_), {},
                                      dataset::ProjectionOptions{});
  BuildSettings settings;
  settings.frame_stride = 4;
  const BuildResult r = BuildSceneGraph(*sequence, oracle, {}, settings);
  EXPECT_EQ(r.report.frames_selected, static_cast<size_t>((kFrames + 3) / 4));
  EXPECT_EQ(r.report.frames_used, r.report.frames_selected);
  // A detections file that holds a frame the video does not have.
  testing::TempDir tmp;
  detect::DetectionsFile file;
  file.header.producer = "test";
  FrameDetections stray;
  stray.frame_id = "99999.000";
  stray.image_width = 960;
  stray.image_height = 720;
  file.frames.push_back(stray);
  detect::WriteDetectionsFile(tmp.path() / "d.jsonl", file);
  const detect::FileDetectionSource from_file(tmp.path() / "d.jsonl");
  try {
    BuildSceneGraph(*sequence, from_file, {}, {});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("99999.000"), std::string::npos) << e.what();
  }
  settings.frame_stride = 0;
  try {
    BuildSceneGraph(*sequence, oracle, {}, settings);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    // The library names the option, not a command-line flag.
    EXPECT_EQ(e.exit_code(), ExitCode::kBadConfig);
    EXPECT_NE(std::string(e.what()).find("build.frame_stride must be >= 1"), std::string::npos)
        << e.what();
  }
}

TEST_F(SyntheticBuild, OutputsAreResumable) {
  testing::TempDir out;
  const BuildResult r = Build({});
  const fs::path dir = out.path() / "scene";
  const nlohmann::json options = {{"a", 1}}, inputs = {{"scene", "x"}};
  EXPECT_FALSE(IsBuildComplete(dir, options, inputs));
  WriteBuildOutputs(dir, r, [&] {
    io::WriteJsonAtomically(dir / kConfigUsedName, {{"options", options}, {"inputs", inputs}});
  });
  EXPECT_TRUE(IsBuildComplete(dir, options, inputs));
  EXPECT_FALSE(IsBuildComplete(dir, {{"a", 2}}, inputs));
  const auto report = io::ReadJsonFile(dir / kBuildReportName);
  EXPECT_EQ(report["frames"]["used"], kFrames);
  EXPECT_EQ(io::ReadSceneGraph(dir).nodes().size(), r.graph.nodes().size());
  ForgetPreviousBuild(dir);
  EXPECT_FALSE(IsBuildComplete(dir, options, inputs));
}

}  // namespace
}  // namespace fungraph::graph
