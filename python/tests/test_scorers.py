"""The scorers on small hand-computed cases (values worked out in the comments)."""

import math

import numpy as np
import pytest

import fungraph


def test_task1_ap_of_one_prediction_with_iou_0_6():
    # One rotate (class 1) instance of 4 vertices; the prediction covers 3 of them and one
    # background vertex: IoU = 3 / 5 = 0.6. The official thresholds are 0.5, 0.55, 0.6..., 0.9 and
    # a match needs IoU > threshold, so it matches at 0.5 and 0.55 only: AP = 2/9; AP50, AP25 and
    # AP10 are 1. Classes without GT are NaN and do not enter the mean.
    gt = np.array([1001, 1001, 1001, 1001, 0, 0], dtype=np.uint32)
    r = fungraph.segmentation_ap(gt, [([1, 2, 3, 4], 0.9, 1)])
    assert r.ap == pytest.approx(2 / 9, abs=1e-12)
    assert (r.ap50, r.ap25, r.ap10) == (1.0, 1.0, 1.0)
    rotate = r.classes[0]
    assert rotate.name == "rotate" and rotate.has_gt and rotate.num_gt_instances == 1
    assert all(math.isnan(c.ap) for c in r.classes[1:])
    assert r.to_dict()["average"]["ap"] == pytest.approx(2 / 9, abs=1e-12)


def test_task1_false_positive_above_the_match():
    # Two class-1 predictions: a wrong one (score 0.9) and a perfect one (0.8). PR points by
    # increasing score: (P 1/2, R 1) at 0.8, (P 0, R 0) at 0.9, then (P 1, R 0). With the
    # official step widths (R_{j-1} - R_{j+1}) / 2 over R = [1, 0, 0] (R_{-1} = R_0, trailing 0):
    # [0.5, 0.5, 0], so AP = 0.5 * 0.5 + 0 * 0.5 + 1 * 0 = 0.25 at every threshold.
    gt = np.array([1001, 1001, 0, 0], dtype=np.uint32)
    r = fungraph.segmentation_ap(gt, [([2, 3], 0.9, 1), ([0, 1], 0.8, 1)])
    assert r.ap == pytest.approx(0.25) and r.ap50 == pytest.approx(0.25)


def test_excluded_vertices_leave_gt_and_predictions():
    # Vertex 2 is excluded (255): the prediction [0, 1, 2] becomes [0, 1] = the GT (IoU 1).
    gt = np.array([1001, 1001, 255, 0], dtype=np.uint32)
    r = fungraph.segmentation_ap(gt, [([0, 1, 2], 0.7, 1)])
    assert r.ap == 1.0 and r.num_excluded_vertices == 1


def test_task2_pools_descriptions_into_one_class():
    units = [fungraph.EvalUnit("v_a", [1, 1, 0, 0], [fungraph.PredictionMask([0, 1], 0.9)]),
             fungraph.EvalUnit("v_b", [0, 0, 1, 1], [fungraph.PredictionMask([0, 1], 0.8)])]
    # Pooled: TP (0.9), FP (0.8), one GT missed. Points: (P 1/2, R 1/2), (P 1, R 1/2), (P 1, R 0);
    # widths over R = [1/2, 1/2, 0]: [0, 1/4, 1/4], so AP = 1/4 + 1/4 = 0.5.
    r = fungraph.score_segmentation(units, task=2)
    assert len(r.classes) == 1 and r.num_units == 2
    assert r.ap50 == pytest.approx(0.5)


def test_gt_builders_follow_the_official_preparation():
    a = [fungraph.Annotation("a0", [0, 1], "rotate"), fungraph.Annotation("a1", [2, 3], "hook_pull"),
         fungraph.Annotation("x", [3], "exclude")]
    gt1 = fungraph.build_task1_gt(a, 5)
    assert gt1.dtype == np.uint32
    assert gt1.tolist() == [1001, 1001, 4002, 255, 0]  # class*1000 + k + 1; exclusion wins
    d = fungraph.TaskDescription("d", "pull the handle", ["a1"])
    assert fungraph.build_task2_gt(a, d, 5).tolist() == [0, 0, 1, 1, 0]  # annotation over 255
    assert fungraph.excluded_indices(a, 5).tolist() == [3]


def test_grounding_success_counts_iou_after_exclusion():
    q1 = fungraph.QueryInput([1, 2, 3, 4], [3, 4, 5], excluded=[5], visit_id="v", desc_id="d1")
    q2 = fungraph.QueryInput([1, 2], [7, 8], visit_id="v", desc_id="d2")
    r = fungraph.score_grounding_success([q1, q2])
    assert r.queries[0].iou == pytest.approx(0.5)  # {3,4} / {1,2,3,4}
    assert r.queries[0].success25 and not r.queries[1].success_any
    assert (r.total.num_queries, r.total.num_success25) == (2, 1)
    assert r.total.rate25 == pytest.approx(0.5)
    assert r.to_dict()["total"]["queries"] == 2


def coco_gt():
    return fungraph.coco_from_json({
        "images": [{"id": 1, "file_name": "a.jpg", "width": 100, "height": 100}],
        "annotations": [{"id": 1, "image_id": 1, "category_id": 3, "bbox": [0, 0, 10, 10],
                         "area": 100, "iscrowd": 0}],
        "categories": [{"id": 3, "name": "knob"}]})


def test_coco_map_of_a_box_with_iou_0_83():
    # det [0, 0, 10, 8.3] inside the GT [0, 0, 10, 10]: IoU 0.83, matched at 0.50..0.80 (seven
    # of the ten thresholds) with precision 1: mAP = 0.7, mAP50 = 1.
    gt = coco_gt()
    r = fungraph.evaluate_coco(gt, [fungraph.CocoResult(1, 3, (0, 0, 10, 8.3), 0.9)])
    assert r.map == pytest.approx(0.7) and r.map50 == pytest.approx(1.0)
    same = fungraph.evaluate_coco_arrays(gt, np.array([1]), np.array([3]),
                                         np.array([[0, 0, 10, 8.3]]), np.array([0.9]))
    assert same.map == r.map and same.categories[0].name == "knob"
    assert fungraph.evaluate_coco(gt, []).map == 0.0


def test_coco_detection_on_an_unknown_image_is_bad_input():
    with pytest.raises(fungraph.BadInputError):
        fungraph.evaluate_coco(coco_gt(), [fungraph.CocoResult(99, 3, (0, 0, 1, 1), 0.5)])


def test_scan_index_finds_neighbours_within_the_radius():
    scan = np.array([[0, 0, 0], [0.004, 0, 0], [0.02, 0, 0], [90.0, 0, 0]], dtype=np.float64)
    index = fungraph.ScanIndex(scan)
    assert len(index) == 4
    assert index.associate([[0.001, 0, 0]]).tolist() == [0, 1]
    assert index.associate([[0.001, 0, 0]], neighbours=1).tolist() == [0]
    assert index.associate([[0.5, 0, 0]]).size == 0
