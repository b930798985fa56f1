# %% [markdown]
# # fungraph from Python: a synthetic kitchen, its graph, its scores, a frame with its boxes
#
# A notebook in py:percent form (run it cell by cell in Jupyter / VS Code, or as a script):
#
#     PYTHONPATH=build/python FUNGRAPH_BIN_DIR=build/bin /usr/bin/python3 python/examples/tour.py [OUT]
#
# It writes OUT/frame_boxes.png. Env: TOUR_FRAMES (default 60), TOUR_SIZE (default 640x480).

# %%
import os
import pathlib
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import fungraph  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("FUNGRAPH_BIN_DIR", REPO / "build" / "bin"))
OUT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="fungraph-tour-"))
CONFIG = REPO / "configs" / "fungraph.json"
fungraph.set_log_level("warn")

# %% [markdown]
# ## 1. A synthetic scene in the exact SceneFun3D layout
# The generator is an executable; everything after it is the Python API.

# %%
subprocess.run([str(BIN / "fungraph-synth"), "--out", str(OUT / "scenes"), "--preset", "kitchen",
                "--seed", "7", "--visit-id", "900001", "--videos", "1",
                "--frames", os.environ.get("TOUR_FRAMES", "60"),
                "--size", os.environ.get("TOUR_SIZE", "640x480"), "--log-level", "warn"],
               check=True)
scene = fungraph.Scene(OUT / "scenes" / "900001")
scan = scene.laser_scan()  # scan.points: N x 3 float64 view, scan.colors: N x 3 uint8
annotations = scene.annotations()
print(scene, scan.points.shape, len(annotations), "annotations",
      len(scene.descriptions()), "task descriptions")

# %% [markdown]
# ## 2. Its scene graph, from oracle detections

# %%
result = fungraph.build(scene=scene.dir, detector="oracle", config=CONFIG)
graph = result.graph
print(graph, "built from", result.report["frames"]["used"], "frames")
for node in graph.nodes[:6]:
    print(f"  {node.id:4} {node.kind:7} {node.label:16} {node.affordance or '':10} "
          f"parent={node.parent_id or '-':4} points={len(node.points)}")

# %% [markdown]
# ## 3. Scores: Task 1 AP of the element nodes, then grounding success of the rule grounder

# %%
index = fungraph.ScanIndex(scan.points)
gt = fungraph.build_task1_gt(annotations, len(scan))
predictions = fungraph.graph_predictions(graph, index)
seg = fungraph.score_segmentation([fungraph.EvalUnit(scene.visit_id, gt, predictions)])
print(f"Task 1: ap {seg.ap:.3f}  ap50 {seg.ap50:.3f}  ap25 {seg.ap25:.3f}  ap10 {seg.ap10:.3f}")

grounder = fungraph.RuleGrounder()
answers = {a.desc_id: a for a in grounder.ground_all(
    graph, fungraph.read_task_queries(scene.descriptions_path, scene.visit_id))}
by_id = {a.annot_id: a for a in annotations}
excluded = fungraph.excluded_indices(annotations, len(scan))
queries = []
for d in scene.descriptions():
    answer = answers[d.desc_id]
    truth = np.unique(np.concatenate([by_id[i].indices for i in d.annot_ids]))
    points = [graph.get(e).points for e in answer.element_ids]
    predicted = index.associate(np.concatenate(points)) if points else []
    queries.append(fungraph.QueryInput(truth, predicted, excluded, scene.visit_id, d.desc_id, d.text))
success = fungraph.score_grounding_success(queries)
print(f"grounding: {success.total.num_queries} queries, success at IoU>=0.25 "
      f"{success.total.rate25:.3f}, IoU>0 {success.total.rate_any:.3f}")

# %% [markdown]
# ## 4. A frame with the graph's boxes
# Node boxes are projected with the frame's pose and intrinsics; a node is drawn when enough of
# its points sit at the depth the frame measured (visible, not behind a wall).

# %%
def visible(node, frame, tolerance_m=0.05, min_share=0.2):
    uv, z = fungraph.project_points(node.points, frame.info)
    cols, rows = np.floor(uv[:, 0] + 0.5), np.floor(uv[:, 1] + 0.5)
    depth = frame.depth_m
    inside = (z > 0) & (cols >= 0) & (rows >= 0) & (cols < depth.shape[1]) & (rows < depth.shape[0])
    if not inside.any():
        return False
    measured = depth[rows[inside].astype(int), cols[inside].astype(int)]
    return np.mean(np.abs(measured - z[inside]) < tolerance_m) >= min_share


def boxes_in_frame(graph, frame):
    """(node, image box) of the nodes the frame sees."""
    out = []
    for node in graph.nodes:
        box = fungraph.box_in_frame(node.bbox_min, node.bbox_max, frame.info)
        if box is not None and visible(node, frame):
            out.append((node, box))
    return out


# The frame (of every fifth) that sees the most functional elements.
video = scene.open_video()
frames = [video.load(i) for i in range(0, len(video), 5)]
frame, boxes = max(((f, boxes_in_frame(graph, f)) for f in frames),
                   key=lambda fb: sum(node.kind == "element" for node, _ in fb[1]))

fig, ax = plt.subplots(figsize=(8, 6))
ax.imshow(frame.rgb)
for node, box in boxes:
    colour = "tab:orange" if node.kind == "element" else "tab:blue"
    ax.add_patch(plt.Rectangle(box[:2], box[2] - box[0], box[3] - box[1], fill=False,
                               edgecolor=colour, linewidth=1.5))
    ax.text(box[0], box[1] - 2, f"{node.id} {node.affordance or node.label}", color=colour,
            fontsize=7)
ax.set_title(f"{scene.visit_id} frame {frame.info.frame_id}: {len(boxes)} nodes")
ax.set_axis_off()
fig.savefig(OUT / "frame_boxes.png", dpi=100, bbox_inches="tight")
print("wrote", OUT / "frame_boxes.png", f"({len(boxes)} boxes)")
