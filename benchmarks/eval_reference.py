#!/usr/bin/env python3
"""Independent numpy reference of the SceneFun3D Task 1 / Task 2 AP (FORMATS.md section 4).

Written from the protocol text, separately from fungraph's C++ scorer, for the differential test
(tests/eval) and the speed benchmark (benchmarks/run_eval_benchmark.sh). Only python3 + numpy.

  eval_reference.py seg    --gt GT_DIR --pred PRED_DIR --out result.json   (Task 1)
  eval_reference.py ground --gt GT_DIR --pred PRED_DIR --out result.json   (Task 2)
  eval_reference.py seg|ground --cases ROOT    (every ROOT/<case>/{gt,pred} -> ROOT/<case>/reference.json)
  --classes all|paper7   (Task 1 only for paper7: GT instances and predictions of classes 8 and 9
                          are dropped, the seven other classes listed and averaged)

Works on full per-vertex masks like the official toolkit: decode each RLE mask over the scan,
drop excluded vertices (GT value 255) from GT and predictions, drop predictions left empty.
Output: {"average": {ap, ap50, ap25, ap10}, "classes": [{class_id, ap, ap50, ap25, ap10,
"ap_per_threshold"}], ...} with fractions (null where a class has no GT).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

EXCLUDE = 255
CLASS_NAMES = ["rotate", "key_press", "tip_push", "hook_pull", "pinch_pull", "hook_turn",
               "foot_push", "plug_in", "unplug"]


def thresholds():
    # The nine official thresholds exactly as np.arange(0.5, 0.95, 0.05) yields them, then 0.25
    # and 0.10.
    return list(np.arange(0.5, 0.95, 0.05)) + [0.25, 0.10]


def read_gt(path):
    with open(path, "rb") as f:
        data = f.read()
    return np.array(data.split(), dtype=np.int64)


def decode_rle(text, n):
    vals = np.array(text.split(), dtype=np.int64)
    mask = np.zeros(n, dtype=bool)
    if vals.size % 2:
        raise ValueError("odd RLE")
    for start, length in zip(vals[0::2], vals[1::2]):
        if start < 1 or start - 1 + length > n:
            raise ValueError("RLE run beyond the vertex count")
        mask[start - 1:start - 1 + length] = True
    return mask


def decode_rle_official(text, n):
    """As the official rle_decode: any order, overlaps, slices clipped by numpy, odd value dropped."""
    s = text.split()
    starts = np.asarray(s[0::2], dtype=np.int64)
    nums = np.asarray(s[1::2], dtype=np.int64)
    starts = starts[:nums.size] - 1
    mask = np.zeros(n, dtype=bool)
    for lo, hi in zip(starts, starts + nums):
        mask[lo:hi] = True
    return mask


def read_predictions(pred_dir, unit, n, task, official=False):
    path = os.path.join(pred_dir, unit + ".txt")
    if not os.path.isfile(path):
        return []
    preds = []
    with open(path) as f:
        for line in f:
            if official:
                line = line.split("#", 1)[0]  # np.loadtxt comments
            parts = line.split()
            if not parts:
                continue
            with open(os.path.join(pred_dir, parts[0])) as mf:
                text = mf.read()
                mask = decode_rle_official(text, n) if official else decode_rle(text, n)
            cls = int(parts[1]) if task == 1 else 1
            preds.append((mask, cls, float(parts[-1])))
    return preds


def class_ids(task, classes):
    if task == 2:
        return [1]
    return list(range(1, 8)) if classes == "paper7" else list(range(1, 10))


def gt_instances(ids, task, classes="all"):
    """(id, class, vertex mask) of every GT instance of the class set, increasing id."""
    out = []
    values = np.unique(ids)
    for v in values:
        v = int(v)
        if v == 0 or v == EXCLUDE:
            continue
        inst_id = v + 1000 if (task == 2 and 0 < v < EXCLUDE) else v
        cls = inst_id // 1000
        if inst_id < 1000 or cls not in class_ids(task, classes):
            continue
        out.append((inst_id, cls, ids == v))
    return out


def pr_ap(score, true, hard_fn):
    """AP of the protocol: one PR point per distinct score, (recall 0, precision 1) appended,
    sum_j P_j (R_{j-1} - R_{j+1}) / 2 with R_{-1} = R_0 and a trailing 0."""
    score = np.asarray(score, dtype=np.float64)
    true = np.asarray(true, dtype=np.float64)
    total_true = true.sum()
    P, R = [], []
    for s in np.unique(score):  # ascending
        sel = score >= s
        tp = true[sel].sum()
        fp = sel.sum() - tp
        fn = (total_true - tp) + hard_fn
        P.append(tp / (tp + fp))
        R.append(tp / (tp + fn))
    P.append(1.0)
    R.append(0.0)
    ap = 0.0
    for j in range(len(P)):
        r_prev = R[j - 1] if j > 0 else R[0]
        r_next = R[j + 1] if j + 1 < len(R) else 0.0
        ap += P[j] * (r_prev - r_next) / 2.0
    return ap


def score_units(units, task, classes="all"):
    """units: list of (gt_ids, [(mask, class, confidence), ...])."""
    scored = class_ids(task, classes)
    prepared = []
    for ids, preds in units:
        keep = ids != EXCLUDE
        ids_k = ids[keep]
        gts = [(i, c, m[keep]) for (i, c, m) in gt_instances(ids, task, classes)]
        kept = []
        for mask, cls, conf in preds:
            if cls not in scored:
                continue
            m = mask[keep]
            if not m.any():
                continue
            kept.append((m, cls, conf))
        # IoU of every (gt, pred) of the same class
        iou = np.zeros((len(gts), len(kept)))
        for gi, (_, gc, gm) in enumerate(gts):
            for pi, (pm, pc, _) in enumerate(kept):
                if gc != pc:
                    continue
                inter = np.count_nonzero(gm & pm)
                if inter:
                    iou[gi, pi] = inter / (np.count_nonzero(gm) + np.count_nonzero(pm) - inter)
        prepared.append((gts, kept, iou))
        del ids_k

    result = {"classes": []}
    ths = thresholds()
    for c in scored:
        has_gt = any(g[1] == c for gts, _, _ in prepared for g in gts)
        has_pred = any(p[1] == c for _, kept, _ in prepared for p in kept)
        per_t = []
        for th in ths:
            if not has_gt:
                per_t.append(float("nan"))
                continue
            if not has_pred:
                per_t.append(0.0)
                continue
            score, true, hard_fn = [], [], 0
            for gts, kept, iou in prepared:
                used = [False] * len(kept)
                for gi, g in enumerate(gts):
                    if g[1] != c:
                        continue
                    best = None  # score credited to this GT
                    for pi, p in enumerate(kept):  # file order
                        if p[1] != c or used[pi] or not iou[gi, pi] > th:
                            continue
                        if best is None:
                            best = p[2]
                            used[pi] = True
                        else:  # duplicate: the lower score is a false positive, not consumed
                            score.append(min(best, p[2]))
                            true.append(0)
                            best = max(best, p[2])
                    if best is None:
                        hard_fn += 1
                    else:
                        score.append(best)
                        true.append(1)
                for pi, p in enumerate(kept):
                    if p[1] != c:
                        continue
                    if not any(iou[gi, pi] > th for gi, g in enumerate(gts) if g[1] == c):
                        score.append(p[2])
                        true.append(0)
            per_t.append(pr_ap(score, true, hard_fn))
        entry = {"class_id": c, "has_gt": has_gt, "ap_per_threshold": per_t}
        if has_gt:
            entry.update(ap=float(np.mean(per_t[:9])), ap50=per_t[0], ap25=per_t[9], ap10=per_t[10])
        else:
            entry.update(ap=None, ap50=None, ap25=None, ap10=None)
        result["classes"].append(entry)
    with_gt = [e for e in result["classes"] if e["has_gt"]]
    avg = {}
    for k in ("ap", "ap50", "ap25", "ap10"):
        avg[k] = float(np.mean([e[k] for e in with_gt])) if with_gt else None
    result["average"] = avg
    for e in result["classes"]:
        e["ap_per_threshold"] = [None if isinstance(v, float) and math.isnan(v) else v
                                 for v in e["ap_per_threshold"]]
    return result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("command", choices=["seg", "ground"])
    ap.add_argument("--gt")
    ap.add_argument("--pred")
    ap.add_argument("--out")
    ap.add_argument("--cases", help="folder of <case>/{gt,pred} sub-folders (one python start)")
    ap.add_argument("--classes", choices=["all", "paper7"], default="all")
    ap.add_argument("--official", action="store_true",
                    help="read submissions as the official scripts (numpy RLE slicing, comments); "
                         "class ids outside the class set are skipped either way")
    a = ap.parse_args()
    task = 1 if a.command == "seg" else 2
    if task == 2 and a.classes == "paper7":
        ap.error("--classes paper7 for Task 2 needs annotation labels, which GT folders lack")
    if a.cases:
        jobs = [(os.path.join(a.cases, c, "gt"), os.path.join(a.cases, c, "pred"),
                 os.path.join(a.cases, c, "reference.json"))
                for c in sorted(os.listdir(a.cases)) if os.path.isdir(os.path.join(a.cases, c, "gt"))]
    elif a.gt and a.pred and a.out:
        jobs = [(a.gt, a.pred, a.out)]
    else:
        ap.error("give --gt, --pred and --out, or --cases")
    for gt, pred, out in jobs:
        names = sorted(f[:-4] for f in os.listdir(gt) if f.endswith(".txt"))
        units = []
        for name in names:
            ids = read_gt(os.path.join(gt, name + ".txt"))
            units.append((ids, read_predictions(pred, name, ids.size, task, a.official)))
        res = score_units(units, task, a.classes)
        res["class_set"] = a.classes
        res["units"] = len(units)
        with open(out, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
