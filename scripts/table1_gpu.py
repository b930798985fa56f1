#!/usr/bin/env python3
"""The paper's Table I (2D detection of functional elements) on a GPU machine.

fungraph-dataset writes the T and ST datasets (COCO JSON + an ultralytics data.yaml); this script
trains and runs the paper's detectors on them and writes COCO results files that
`fungraph-eval coco` scores (mAP50:95 and mAP50, as pycocotools):

  train     fine-tune YOLOv11 or RT-DETR (ultralytics) on a dataset's data.yaml;
  predict   run a fine-tuned model over a COCO set's images, on full frames or with SAHI sliced
            inference (the sahi package; ST models, as the paper);
  zeroshot  YOLO-World or GroundingDINO with their standard prompt set plus the paper's element
            words ("knob", "handle", "button", "switch", "pedal", "general functional
            interactive element"); each prediction is given the label of the ground-truth box it
            overlaps most (IoU), "solely to evaluate their detection capabilities".

Needs `pip install ultralytics sahi transformers torch` and the weights: NONE of that is on the
fungraph build machines, so the model calls are not run by the test suite. The model-free parts
(the data.yaml reader, class-name to category-id mapping, the best-overlap relabelling, the COCO
results writer) run in `--self-test`, which the test suite calls and whose results file it
scores with fungraph-eval coco.

Example (a GPU machine, after `fungraph-dataset` wrote T/ and ST/):
  python3 scripts/table1_gpu.py train --arch rtdetr --weights rtdetr-l.pt --data ST/data.yaml \\
      --epochs 100 --imgsz 640 --project runs --name rtdetr-ST
  python3 scripts/table1_gpu.py predict --arch rtdetr --weights runs/rtdetr-ST/weights/best.pt \\
      --coco T/annotations/instances_val.json --images T/images/val --sahi --slice 640 \\
      --overlap 0.2 --out rtdetr-ST-sahi.results.json
  python3 scripts/table1_gpu.py zeroshot --detector yolo-world --weights yolov8x-worldv2.pt \\
      --coco T/annotations/instances_val.json --images T/images/val --out yolo-world.results.json
  fungraph-eval coco --gt T/annotations/instances_val.json --results rtdetr-ST-sahi.results.json
"""

import argparse
import json
import os
import sys

# The words the paper adds to the zero-shot detectors' prompts.
ELEMENT_PROMPTS = ["knob", "handle", "button", "switch", "pedal",
                   "general functional interactive element"]
# YOLO-World's standard vocabulary (its COCO-80 default classes).
COCO80 = [
    "person", "bicycle", "car", "motorcycle", "airplane", "bus", "train", "truck", "boat",
    "traffic light", "fire hydrant", "stop sign", "parking meter", "bench", "bird", "cat", "dog",
    "horse", "sheep", "cow", "elephant", "bear", "zebra", "giraffe", "backpack", "umbrella",
    "handbag", "tie", "suitcase", "frisbee", "skis", "snowboard", "sports ball", "kite",
    "baseball bat", "baseball glove", "skateboard", "surfboard", "tennis racket", "bottle",
    "wine glass", "cup", "fork", "knife", "spoon", "bowl", "banana", "apple", "sandwich",
    "orange", "broccoli", "carrot", "hot dog", "pizza", "donut", "cake", "chair", "couch",
    "potted plant", "bed", "dining table", "toilet", "tv", "laptop", "mouse", "remote",
    "keyboard", "cell phone", "microwave", "oven", "toaster", "sink", "refrigerator", "book",
    "clock", "vase", "scissors", "teddy bear", "hair drier", "toothbrush"]


class InputError(Exception):
    """Bad input: names the file, the value and what was expected (exit 3)."""


# ----------------------------------------------------------------------------- model-free parts
def read_data_yaml_names(path):
    """Class names by index from an ultralytics data.yaml as fungraph-dataset writes it
    ("names:" then "  <i>: <name>" lines; a "names: [a, b]" list is accepted too)."""
    names = {}
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    for i, line in enumerate(lines):
        if not line.startswith("names:"):
            continue
        rest = line[len("names:"):].strip()
        if rest.startswith("["):
            items = [x.strip().strip("'\"") for x in rest.strip("[]").split(",") if x.strip()]
            return items
        for entry in lines[i + 1:]:
            if not entry.startswith((" ", "\t")) or not entry.strip():
                break
            key, _, value = entry.strip().partition(":")
            if not key.strip().isdigit() or not value.strip():
                raise InputError(f"{path}: names entry {entry.strip()!r}: expected '<index>: <name>'")
            names[int(key)] = value.strip().strip("'\"")
        break
    if not names or sorted(names) != list(range(len(names))):
        raise InputError(f"{path}: no 'names:' block with indices 0..n-1")
    return [names[i] for i in range(len(names))]


def read_coco(path):
    with open(path, encoding="utf-8") as f:
        coco = json.load(f)
    for key in ("images", "annotations", "categories"):
        if not isinstance(coco.get(key), list):
            raise InputError(f"{path}: '{key}' must be a list")
    return coco


def category_ids_by_name(coco, model_names, source):
    """Model class index -> COCO category id, by name; a model class the set lacks is an error."""
    by_name = {c["name"]: c["id"] for c in coco["categories"]}
    missing = [n for n in model_names if n not in by_name]
    if missing:
        raise InputError(f"{source}: model classes {missing} are not categories of the COCO set "
                         f"(expected some of {sorted(by_name)})")
    return [by_name[n] for n in model_names]


def iou_xywh(a, b):
    ax1, ay1, bx1, by1 = a[0] + a[2], a[1] + a[3], b[0] + b[2], b[1] + b[3]
    iw = max(0.0, min(ax1, bx1) - max(a[0], b[0]))
    ih = max(0.0, min(ay1, by1) - max(a[1], b[1]))
    inter = iw * ih
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def relabel_by_best_overlap(results, coco, unmatched="nearest"):
    """The paper's zero-shot protocol: every prediction takes the category of the ground-truth
    box of its image with the highest IoU. A prediction that overlaps no box takes the category
    of the box whose centre is nearest (`unmatched="nearest"`: it stays a false positive) or is
    dropped (`"drop"`); predictions in images without ground truth are dropped either way.
    Returns (results, dropped)."""
    boxes = {}
    for a in coco["annotations"]:
        boxes.setdefault(a["image_id"], []).append(a)
    out, dropped = [], 0
    for r in results:
        gts = boxes.get(r["image_id"], [])
        if not gts:
            dropped += 1
            continue
        best = max(gts, key=lambda a: (iou_xywh(r["bbox"], a["bbox"]), -a["id"]))
        if iou_xywh(r["bbox"], best["bbox"]) <= 0:
            if unmatched == "drop":
                dropped += 1
                continue
            cx, cy = r["bbox"][0] + r["bbox"][2] / 2, r["bbox"][1] + r["bbox"][3] / 2
            best = min(gts, key=lambda a: ((a["bbox"][0] + a["bbox"][2] / 2 - cx) ** 2 +
                                           (a["bbox"][1] + a["bbox"][3] / 2 - cy) ** 2, a["id"]))
        out.append(dict(r, category_id=best["category_id"]))
    return out, dropped


def result_record(image_id, category_id, box_xyxy, score):
    x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    return {"image_id": int(image_id), "category_id": int(category_id),
            "bbox": [round(x0, 2), round(y0, 2), round(x1 - x0, 2), round(y1 - y0, 2)],
            "score": round(float(score), 5)}


def write_results(path, results):
    """COCO results JSON, written to a temporary name and renamed (never half-written)."""
    results = sorted(results, key=lambda r: (r["image_id"], -r["score"], r["category_id"],
                                             r["bbox"]))
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(results, f)
    os.replace(tmp, path)
    return len(results)


def image_paths(coco, images_dir):
    paths = []
    for im in coco["images"]:
        p = os.path.join(images_dir, im["file_name"])
        if not os.path.exists(p):
            raise InputError(f"{p}: image of COCO image {im['id']} not found")
        paths.append((im["id"], p))
    return paths


# ----------------------------------------------------------------------------- model calls (GPU)
def ultralytics_model(arch, weights):
    import ultralytics  # noqa: deferred, GPU machines only
    if arch == "rtdetr":
        return ultralytics.RTDETR(weights)
    return ultralytics.YOLO(weights)


def train(args):
    config = dict(data=args.data, epochs=args.epochs, imgsz=args.imgsz, batch=args.batch,
                  seed=args.seed, deterministic=True, project=args.project, name=args.name,
                  device=args.device)
    if args.dry_run:
        print(json.dumps({"arch": args.arch, "weights": args.weights, **config}, indent=1))
        return 0
    read_data_yaml_names(args.data)  # fail early on a dataset fungraph did not write
    ultralytics_model(args.arch, args.weights).train(**config)
    return 0


def predict(args):
    coco = read_coco(args.coco)
    images = image_paths(coco, args.images)
    model = ultralytics_model(args.arch, args.weights)
    names = [model.names[i] for i in range(len(model.names))]
    category_of = category_ids_by_name(coco, names, args.weights)
    results = []
    if args.sahi:
        from sahi import AutoDetectionModel  # noqa: deferred
        from sahi.predict import get_sliced_prediction
        sliced = AutoDetectionModel.from_pretrained(
            model_type="ultralytics", model_path=args.weights, confidence_threshold=args.min_score,
            device=args.device or "cuda:0")
        for image_id, path in images:
            pred = get_sliced_prediction(
                path, sliced, slice_height=args.slice, slice_width=args.slice,
                overlap_height_ratio=args.overlap, overlap_width_ratio=args.overlap,
                perform_standard_pred=not args.no_full_frame, verbose=0)
            for p in pred.object_prediction_list:
                results.append(result_record(image_id, category_of[p.category.id],
                                             p.bbox.to_xyxy(), p.score.value))
    else:
        for image_id, path in images:
            r = model.predict(path, conf=args.min_score, imgsz=args.imgsz, verbose=False,
                              device=args.device)[0]
            for box, cls, score in zip(r.boxes.xyxy.tolist(), r.boxes.cls.tolist(),
                                       r.boxes.conf.tolist()):
                results.append(result_record(image_id, category_of[int(cls)], box, score))
    print(f"{write_results(args.out, results)} detections -> {args.out}")
    return 0


def zeroshot(args):
    coco = read_coco(args.coco)
    images = image_paths(coco, args.images)
    prompts = list(COCO80)
    if args.prompts:
        with open(args.prompts, encoding="utf-8") as f:
            prompts = [line.strip() for line in f if line.strip()]
    prompts += [p for p in ELEMENT_PROMPTS if p not in prompts]
    raw = []
    if args.detector == "yolo-world":
        import ultralytics  # noqa: deferred
        model = ultralytics.YOLOWorld(args.weights)
        model.set_classes(prompts)
        for image_id, path in images:
            r = model.predict(path, conf=args.min_score, verbose=False, device=args.device)[0]
            for box, score in zip(r.boxes.xyxy.tolist(), r.boxes.conf.tolist()):
                raw.append(result_record(image_id, 0, box, score))
    else:
        import torch  # noqa: deferred
        from PIL import Image
        from transformers import AutoModelForZeroShotObjectDetection, AutoProcessor
        processor = AutoProcessor.from_pretrained(args.weights)
        model = AutoModelForZeroShotObjectDetection.from_pretrained(args.weights)
        model.to(args.device or "cuda")
        text = ". ".join(prompts) + "."
        for image_id, path in images:
            image = Image.open(path).convert("RGB")
            inputs = processor(images=image, text=text, return_tensors="pt").to(model.device)
            with torch.no_grad():
                outputs = model(**inputs)
            r = processor.post_process_grounded_object_detection(
                outputs, inputs.input_ids, threshold=args.min_score, text_threshold=args.min_score,
                target_sizes=[image.size[::-1]])[0]
            for box, score in zip(r["boxes"].tolist(), r["scores"].tolist()):
                raw.append(result_record(image_id, 0, box, score))
    results, dropped = relabel_by_best_overlap(raw, coco, args.unmatched)
    print(f"{write_results(args.out, results)} detections -> {args.out} "
          f"({dropped} dropped: no ground truth to relabel with)")
    return 0


# ----------------------------------------------------------------------------- self-test
def self_test(out_dir):
    """The model-free parts on a tiny hand-made set; writes OUT/gt.json, OUT/data.yaml and
    OUT/zeroshot.results.json (relabelled by best overlap) for the C++ test to score."""
    os.makedirs(out_dir, exist_ok=True)
    gt = {"images": [{"id": 1, "file_name": "a.jpg", "width": 100, "height": 100},
                     {"id": 2, "file_name": "b.jpg", "width": 100, "height": 100}],
          "annotations": [
              {"id": 1, "image_id": 1, "category_id": 1, "bbox": [10, 10, 20, 20], "area": 400,
               "iscrowd": 0},
              {"id": 2, "image_id": 1, "category_id": 4, "bbox": [60, 60, 20, 10], "area": 200,
               "iscrowd": 0},
              {"id": 3, "image_id": 2, "category_id": 4, "bbox": [0, 0, 50, 50], "area": 2500,
               "iscrowd": 0}],
          "categories": [{"id": i + 1, "name": n} for i, n in enumerate(
              ["rotate", "key_press", "tip_push", "hook_pull"])]}
    with open(os.path.join(out_dir, "gt.json"), "w", encoding="utf-8") as f:
        json.dump(gt, f)
    with open(os.path.join(out_dir, "data.yaml"), "w", encoding="utf-8") as f:
        f.write("path: x\ntrain: images/train\nval: images/val\nnc: 4\nnames:\n"
                "  0: rotate\n  1: key_press\n  2: tip_push\n  3: hook_pull\n")
    names = read_data_yaml_names(os.path.join(out_dir, "data.yaml"))
    assert names == ["rotate", "key_press", "tip_push", "hook_pull"], names
    assert category_ids_by_name(gt, names[::-1], "model") == [4, 3, 2, 1]
    try:
        category_ids_by_name(gt, ["rotate", "lever"], "model.pt")
        raise AssertionError("an unknown class must be refused")
    except InputError as e:
        assert "lever" in str(e) and "model.pt" in str(e), e
    raw = [result_record(1, 0, [10, 10, 30, 30], 0.9),   # exactly box 1 -> rotate
           result_record(1, 0, [58, 58, 80, 72], 0.8),   # overlaps box 2 -> hook_pull
           result_record(1, 0, [40, 40, 45, 45], 0.7),   # overlaps nothing: nearest is box 1
           result_record(2, 0, [0, 0, 25, 50], 0.6),     # half of box 3 (IoU 0.5) -> hook_pull
           result_record(3, 0, [0, 0, 5, 5], 0.5)]       # no ground truth in image 3: dropped
    relabelled, dropped = relabel_by_best_overlap(raw, gt)
    assert [r["category_id"] for r in relabelled] == [1, 4, 1, 4] and dropped == 1, relabelled
    strict, dropped = relabel_by_best_overlap(raw, gt, "drop")
    assert len(strict) == 3 and dropped == 2
    assert abs(iou_xywh([0, 0, 25, 50], [0, 0, 50, 50]) - 0.5) < 1e-12
    write_results(os.path.join(out_dir, "zeroshot.results.json"), relabelled)
    print(f"self-test passed: {out_dir}")
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command")
    t = sub.add_parser("train", help="fine-tune YOLOv11 or RT-DETR on a data.yaml")
    t.add_argument("--arch", choices=["yolo11", "rtdetr"], required=True)
    t.add_argument("--weights", required=True, help="pretrained weights, e.g. yolo11x.pt")
    t.add_argument("--data", required=True, help="data.yaml written by fungraph-dataset")
    t.add_argument("--epochs", type=int, default=100)
    t.add_argument("--imgsz", type=int, default=640)
    t.add_argument("--batch", type=int, default=16)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--project", default="runs")
    t.add_argument("--name", default=None)
    t.add_argument("--device", default=None)
    t.add_argument("--dry-run", action="store_true", help="print the training arguments only")
    for name, helptext in [("predict", "run a fine-tuned model over a COCO set"),
                           ("zeroshot", "YOLO-World / GroundingDINO with best-overlap labels")]:
        q = sub.add_parser(name, help=helptext)
        q.add_argument("--weights", required=True)
        q.add_argument("--coco", required=True, help="the set's instances_<split>.json")
        q.add_argument("--images", required=True, help="the set's images/<split> folder")
        q.add_argument("--out", required=True, help="COCO results file to write")
        q.add_argument("--min-score", type=float, default=0.001)
        q.add_argument("--device", default=None)
        if name == "predict":
            q.add_argument("--arch", choices=["yolo11", "rtdetr"], required=True)
            q.add_argument("--imgsz", type=int, default=640)
            q.add_argument("--sahi", action="store_true", help="SAHI sliced inference")
            q.add_argument("--slice", type=int, default=640, help="slice size (px)")
            q.add_argument("--overlap", type=float, default=0.2, help="slice overlap ratio")
            q.add_argument("--no-full-frame", action="store_true",
                           help="SAHI without the extra full-frame prediction")
        else:
            q.add_argument("--detector", choices=["yolo-world", "grounding-dino"], required=True)
            q.add_argument("--prompts", help="standard prompt set, one per line (default: COCO-80)")
            q.add_argument("--unmatched", choices=["nearest", "drop"], default="nearest",
                           help="predictions that overlap no ground truth box")
    s = sub.add_parser("self-test", help="the model-free parts, no models")
    s.add_argument("out", help="folder for the self-test's files")
    args = p.parse_args(argv)
    try:
        if args.command == "train":
            return train(args)
        if args.command == "predict":
            return predict(args)
        if args.command == "zeroshot":
            return zeroshot(args)
        if args.command == "self-test":
            return self_test(args.out)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 3
    except ImportError as e:
        print(f"error: {e.name or e}: this step needs the GPU packages "
              "(pip install ultralytics sahi transformers torch)", file=sys.stderr)
        return 4
    p.print_help()
    return 2


if __name__ == "__main__":
    sys.exit(main())
