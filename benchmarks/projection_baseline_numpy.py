#!/usr/bin/python3
"""numpy baseline of fungraph-dataset's projection-and-occlusion stage.

Does what the SceneFun3D toolkit does to bring annotations into a frame: take the annotation
points (pcd[indices]), transform them with the frame pose, project with the intrinsics, look the
depth up and compare (vectorised numpy per frame), then per annotation count visible points and
take the box. Same rules as fungraph (lib/fungraph/dataset/projection.h): pixel = floor(u + 0.5),
invalid depth = not visible, |z - d| <= tolerance, keep if area >= theta_area and visible fraction
>= theta_points.

Input: the folder written by `FUNGRAPH_BENCH_EXPORT=DIR bench_dataset_projection`.
Usage: projection_baseline_numpy.py DIR [--min-seconds 2] [--json OUT]
Needs only Debian's python3-numpy. If python3-pil is present, the whole-stage variant that also
decodes the depth PNGs (as the toolkit does with PIL) is timed too.
"""
import argparse
import json
import sys
import time

import numpy as np


def load(d):
    meta = json.load(open(f"{d}/bench.json"))
    pts = np.fromfile(f"{d}/points.f64", dtype="<f8").reshape(-1, 3)
    idx = np.fromfile(f"{d}/indices.u32", dtype="<u4").astype(np.int64)
    sizes = np.array(meta["annotation_sizes"], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    frames = meta["frames"]
    depths = [np.fromfile(f"{d}/{f['depth']}", dtype="<f4").reshape(f["height"], f["width"])
              for f in frames]
    return meta, pts[idx], sizes, offsets, frames, depths


def project_frame(points, sizes, offsets, f, depth, tol, min_area, min_frac):
    t = np.array(f["cam_from_world_colmajor"], dtype=np.float64).reshape(4, 4, order="F")
    pc = points @ t[:3, :3].T + t[:3, 3]
    z = pc[:, 2]
    front = z > 1e-6
    zs = np.where(front, z, 1.0)
    u = f["fx"] * pc[:, 0] / zs + f["cx"]
    v = f["fy"] * pc[:, 1] / zs + f["cy"]
    w, h = f["width"], f["height"]
    inside = front & (u >= -0.5) & (u < w - 0.5) & (v >= -0.5) & (v < h - 0.5)
    col = np.clip(np.floor(u + 0.5).astype(np.int64), 0, w - 1)
    row = np.clip(np.floor(v + 0.5).astype(np.int64), 0, h - 1)
    d = depth[row, col]
    visible = inside & (d > 0) & (np.abs(z - d) <= tol)
    kept = 0
    for a in range(len(sizes)):
        s = slice(offsets[a], offsets[a + 1])
        va = visible[s]
        n = int(va.sum())
        if n == 0:
            continue
        c = col[s][va]
        r = row[s][va]
        area = float(c.max() - c.min() + 1) * float(r.max() - r.min() + 1)
        if area >= min_area and n / sizes[a] >= min_frac:
            kept += 1
    return kept


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--min-seconds", type=float, default=2.0)
    ap.add_argument("--json")
    args = ap.parse_args()
    meta, points, sizes, offsets, frames, depths = load(args.dir)
    tol, min_area, min_frac = (meta["depth_tolerance_m"], meta["min_box_area_px2"],
                               meta["min_visible_fraction"])

    kept = [project_frame(points, sizes, offsets, f, dep, tol, min_area, min_frac)
            for f, dep in zip(frames, depths)]
    cpp = json.load(open(f"{args.dir}/kept_cpp.json"))
    agree = kept == cpp

    n_frames, start = 0, time.perf_counter()
    while True:
        for f, dep in zip(frames, depths):
            project_frame(points, sizes, offsets, f, dep, tol, min_area, min_frac)
        n_frames += len(frames)
        elapsed = time.perf_counter() - start
        if elapsed >= args.min_seconds:
            break
    result = {"projection_frames_per_s": n_frames / elapsed, "frames": len(frames),
              "annotation_points": int(len(points)), "annotations": int(len(sizes)),
              "agrees_with_cpp": agree}

    try:
        from PIL import Image  # the toolkit reads depth PNGs with PIL
        start = time.perf_counter()
        for f in frames:
            dep = np.asarray(Image.open(f["depth_png"]), dtype=np.float32) / 1000.0
            project_frame(points, sizes, offsets, f, dep, tol, min_area, min_frac)
        result["with_png_decode_frames_per_s"] = len(frames) / (time.perf_counter() - start)
    except ImportError:
        result["with_png_decode_frames_per_s"] = None

    print(json.dumps(result, indent=1))
    if args.json:
        json.dump(result, open(args.json, "w"), indent=1)
    if not agree:
        print("baseline and fungraph disagree on kept annotations per frame", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
