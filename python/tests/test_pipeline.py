"""The builder, the scorers on a built graph, the rule grounder and the folder commands, each
compared with what the C++ executables wrote for the same scene (conftest.Synthetic)."""

import json

import numpy as np
import pytest

import fungraph
from conftest import VISIT


def assert_same_graph(a, b):
    assert [n.id for n in a.nodes] == [n.id for n in b.nodes]
    for x, y in zip(a.nodes, b.nodes):
        assert (x.kind, x.label, x.affordance, x.parent_id) == (y.kind, y.label, y.affordance, y.parent_id)
        assert x.num_detections == y.num_detections
        assert np.allclose(x.points, y.points, atol=1e-9, rtol=0)  # graph.json stores doubles
    assert [(e.source_id, e.relation, e.target_id) for e in a.edges] == \
           [(e.source_id, e.relation, e.target_id) for e in b.edges]


def test_build_equals_fungraph_build(synthetic, tmp_path):
    cli = fungraph.read_graph(synthetic.graph_dir)
    result = fungraph.build(scene=synthetic.visit_dir, detector="oracle", config=synthetic.config,
                            out=tmp_path)
    assert result.graph.scene_id == VISIT
    assert_same_graph(result.graph, cli)
    assert result.report["nodes"]["elements"] == sum(n.kind == "element" for n in cli.nodes)
    assert_same_graph(fungraph.read_graph(tmp_path / VISIT), cli)
    assert (tmp_path / VISIT / "build_report.json").exists()


def test_build_from_a_sequence_and_a_source(synthetic):
    scene = fungraph.Scene(synthetic.visit_dir)
    source = fungraph.detection_source(detector="oracle", scene=synthetic.visit_dir,
                                       config=synthetic.config)
    assert source.name == "oracle"
    video = scene.open_video()
    detections = source.detect(video.load(0), 0)
    assert detections.frame_id == video.info(0).frame_id and len(detections) > 0
    d = detections.detections[0]
    k = video.info(0).intrinsics
    assert d.mask.shape == (k.height, k.width) and d.mask.any()
    # Pixel centres are integers, so boxes span [-0.5, width - 0.5).
    assert -0.5 <= d.box[0] < d.box[2] <= k.width and -0.5 <= d.box[1] < d.box[3] <= k.height
    result = fungraph.build_scene_graph(video, source, config=synthetic.config)
    assert result.graph.scene_id == VISIT
    assert_same_graph(result.graph, fungraph.read_graph(synthetic.graph_dir))


def test_build_rejects_unknown_overrides(synthetic):
    with pytest.raises(fungraph.UsageError):
        fungraph.build(scene=synthetic.visit_dir, overrides=["lifting.no_such_key=1"])


def test_task1_ap_on_arrays_equals_fungraph_eval_seg(synthetic):
    expected = synthetic.load_json(synthetic.seg_json)
    scene = fungraph.Scene(synthetic.visit_dir)
    scan = scene.laser_scan()
    gt = fungraph.build_task1_gt(scene.annotations(), len(scan))
    graph = fungraph.read_graph(synthetic.graph_dir)
    predictions = fungraph.graph_predictions(graph, fungraph.ScanIndex(scan.points))
    assert len(predictions) == sum(n.kind == "element" and n.affordance is not None for n in graph.nodes)
    result = fungraph.score_segmentation([fungraph.EvalUnit(VISIT, gt, predictions)])
    for key in ("ap", "ap50", "ap25", "ap10"):
        assert getattr(result, key) == expected["average"][key]  # the same code: exactly equal
    assert result.to_dict()["classes"] == expected["classes"]
    assert expected["average"]["ap50"] > 0  # a non-trivial case


def test_eval_segmentation_folder_command(synthetic, tmp_path):
    expected = synthetic.load_json(synthetic.seg_json)
    j = fungraph.eval_segmentation(out=tmp_path / "seg.json", scenes=synthetic.scenes,
                                   graphs=synthetic.graphs)
    assert j["average"] == expected["average"] and j["classes"] == expected["classes"]
    assert (tmp_path / "seg.md").exists()
    with pytest.raises(fungraph.OutputError):
        fungraph.eval_segmentation(out=tmp_path / "seg.json", scenes=synthetic.scenes,
                                   graphs=synthetic.graphs)
    with pytest.raises(fungraph.UsageError):
        fungraph.eval_segmentation(out=tmp_path / "other.json", scenes=synthetic.scenes)


def test_rule_grounder_equals_fungraph_query(synthetic):
    expected = synthetic.load_json(synthetic.answers)["answers"]
    graph = fungraph.read_graph(synthetic.graph_dir)
    queries = fungraph.read_task_queries(synthetic.descriptions, VISIT)
    grounder = fungraph.RuleGrounder()
    answers = grounder.ground_all(graph, queries)
    assert [a.desc_id for a in answers] == [e["desc_id"] for e in expected]
    assert [a.node_ids for a in answers] == [e["node_ids"] for e in expected]
    assert [a.confidence for a in answers] == pytest.approx([e["confidence"] for e in expected])
    one = grounder.ground(graph, queries[0].description, queries[0].desc_id)
    assert one.node_ids == answers[0].node_ids
    scores = grounder.scores(graph, queries[0].description)
    assert len(scores) == sum(n.kind == "element" for n in graph.nodes)
    assert "verb=" in fungraph.parse_task("Open the fridge")


def test_grounding_through_export_equals_fungraph_eval_queries(synthetic, tmp_path):
    expected = synthetic.load_json(synthetic.queries_json)
    graph = fungraph.read_graph(synthetic.graph_dir)
    answers = fungraph.RuleGrounder().ground_all(
        graph, fungraph.read_task_queries(synthetic.descriptions, VISIT))
    fungraph.write_grounding(tmp_path / "answers.json", VISIT, answers)
    summary = fungraph.export_submission(graphs=synthetic.graphs, scenes=synthetic.scenes,
                                         grounding=tmp_path / "answers.json", out=tmp_path / "sub")
    assert summary["units_written"] == len(answers)
    report = fungraph.validate_submission(pred=tmp_path / "sub", task=2, scenes=synthetic.scenes)
    assert report["units_expected"] == len(answers) and not report["missing_prediction_files"]
    j = fungraph.eval_queries(scenes=synthetic.scenes, pred=tmp_path / "sub", out=tmp_path / "q.json")
    assert j["total"] == expected["total"]
    links = fungraph.eval_links(scenes=synthetic.scenes, graphs=synthetic.graphs, out=tmp_path / "l.json")
    assert links["total"]["elements_total"] > 0


def test_box_in_frame_contains_the_oracle_boxes_of_an_element(synthetic):
    # An element node's 3D box projected with the frame's pose should overlap the oracle's
    # detection of the same element in a frame that sees it.
    graph = fungraph.read_graph(synthetic.graph_dir)
    video = fungraph.Scene(synthetic.visit_dir).open_video()
    source = fungraph.detection_source(scene=synthetic.visit_dir, config=synthetic.config)
    for frame_idx in range(0, len(video), 5):
        frame = video.load(frame_idx)
        boxes = [d.box for d in source.detect(frame, frame_idx).detections if d.kind == "element"]
        projected = [fungraph.box_in_frame(n.bbox_min, n.bbox_max, frame.info)
                     for n in graph.nodes if n.kind == "element"]
        projected = [p for p in projected if p is not None]
        if boxes and projected:
            break
    else:
        pytest.fail("no frame sees an element")

    def iou(a, b):
        ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
        iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
        inter = ix * iy
        return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)

    assert max(iou(b, p) for b in boxes for p in projected) > 0.3
