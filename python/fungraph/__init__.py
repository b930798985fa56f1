"""fungraph from Python: functionality-aware 3D scene graphs (FunGraph, IROS 2025).

The C++ library's readers (SceneFun3D scenes, posed RGB-D folders, graphs, COCO), scorers (Task 1/2
AP, grounding success, COCO mAP, and the folder commands of fungraph-eval), the graph builder and
the rule grounder. Arrays come out as numpy views without copies where the layout allows. Errors
are fungraph.Error subclasses carrying the messages and exit codes of the executables. Guide and
example: docs/python.md.
"""

import numpy as np

from fungraph._core import *  # noqa: F401,F403  (the bindings are the API)
from fungraph._core import PredictionMask, EvalUnit, score_segmentation

__all__ = [name for name in dir() if not name.startswith("_") and name != "np"]
__all__ += ["segmentation_ap", "project_points", "box_in_frame"]


def segmentation_ap(gt_ids, predictions, task=1, classes="all", name="unit"):
    """Task 1 (task=1) or Task 2 (task=2) AP of one unit.

    gt_ids: one id per scan vertex (Task 1: class_id*1000 + k + 1; Task 2: i + 1; 255 excluded,
    0 background). predictions: PredictionMask objects or (vertex_indices, confidence[, class_id])
    tuples, vertex indices sorted and unique. Returns a SegmentationResult.
    """
    masks = [p if isinstance(p, PredictionMask) else PredictionMask(*p) for p in predictions]
    return score_segmentation([EvalUnit(name, gt_ids, masks)], task=task, classes=classes)


def project_points(points_world, info):
    """Pixel coordinates (N x 2) and camera depths (N) of world points seen by a frame.

    info: a FrameInfo (its intrinsics and world_from_cam). Points behind the camera get depth
    <= 0 and meaningless pixels; filter on depth > 0.
    """
    points = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
    cam_from_world = np.linalg.inv(info.world_from_cam)
    p_cam = points @ cam_from_world[:3, :3].T + cam_from_world[:3, 3]
    k = info.intrinsics
    z = p_cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = k.fx * p_cam[:, 0] / z + k.cx
        v = k.fy * p_cam[:, 1] / z + k.cy
    return np.stack([u, v], axis=1), z


def box_in_frame(bbox_min, bbox_max, info):
    """Image box (x_min, y_min, x_max, y_max) of a world axis-aligned box, clipped to the image.

    None when a corner is behind the camera or the box falls outside the image.
    """
    lo, hi = np.asarray(bbox_min, dtype=np.float64), np.asarray(bbox_max, dtype=np.float64)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    uv, depth = project_points(corners, info)
    if np.any(depth <= 0):
        return None
    k = info.intrinsics
    x0, y0 = max(uv[:, 0].min(), 0.0), max(uv[:, 1].min(), 0.0)
    x1, y1 = min(uv[:, 0].max(), float(k.width)), min(uv[:, 1].max(), float(k.height))
    if x1 <= x0 or y1 <= y0:
        return None
    return (x0, y0, x1, y1)
