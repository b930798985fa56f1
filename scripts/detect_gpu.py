#!/usr/bin/env python3
"""Write a fungraph detections file (docs/detections.md) with the FunGraph paper's models.

This is the GPU side of `fungraph-build --detector file`: it runs, per frame,
  * YOLO-World (open vocabulary, ultralytics) for objects, prompted with --object-classes;
  * a fine-tuned RT-DETR (ultralytics) for functional elements, whose class names are the
    SceneFun3D affordances (rotate, key_press, ...; see fungraph-dataset for the training set),
    on full frames or, with --sahi, by SAHI sliced inference (an ST model, as the paper);
  * SAM2 (ultralytics) prompted with every detection's box, for masks;
  * CLIP (open_clip) image embeddings of every detection's crop, for features;
and writes one JSON line per frame after a header line.

With --write-vocabulary OUT it instead writes the closed vocabulary of `fungraph-build --namer
vocab` (the paper's CLIP row of Table V, docs/llm.md): functional-element names (--vocabulary
FILE, one per line, or the default list below) with their CLIP text embeddings, from the same
--clip model as the detections' crop features, so that both live in one feature space.

It needs a GPU machine with `pip install ultralytics open_clip_torch pycocotools sahi` and the model
weights; NONE of that is available on the fungraph build machines, so this script is not run by
the test suite. The test suite only byte-compiles it and runs `--self-test` and
`--self-test-vocabulary`, which exercise the file writers (pure Python, no third-party packages)
and check that fungraph's C++ readers accept their output.

Frame ids must be the ones fungraph's readers give the frames:
  SceneFun3D video  <video>/hires_wide/<video>_<ts>.jpg  -> "<ts>" (e.g. "3081.960")
                    <video>/lowres_wide/<video>_<ts>.png -> "<ts>"
  7-Scenes folder   frame-000010.color.jpg               -> "000010"

Example:
  python3 scripts/detect_gpu.py --video-dir ROOT/420673/42445198 --stream hires \\
      --rtdetr runs/rtdetr-fungraph/best.pt --yolo-world yolov8x-worldv2.pt \\
      --sam sam2.1_b.pt --clip ViT-H-14:laion2b_s32b_b79k \\
      --object-classes configs/object_classes.txt --out 42445198.detections.jsonl
  (add --sahi --slice 640 --slice-overlap 0.2 for a model trained on the ST slices)
  python3 scripts/detect_gpu.py --write-vocabulary element_vocabulary.json \\
      --clip ViT-H-14:laion2b_s32b_b79k
"""

import argparse
import json
import os
import re
import sys

FORMAT = "fungraph-detections"
VERSION = 1
VOCABULARY_FORMAT = "fungraph-namer-vocabulary"
VOCABULARY_VERSION = 1

# The default closed vocabulary of functional elements (SceneFun3D's interactive parts in
# indoor scenes), for --write-vocabulary.
DEFAULT_ELEMENT_VOCABULARY = [
    "cabinet door handle", "cabinet drawer handle", "cabinet door knob", "cabinet drawer knob",
    "door handle", "door knob", "refrigerator handle", "freezer handle", "oven door handle",
    "dishwasher handle", "microwave door handle", "window handle", "wardrobe handle",
    "stove knob", "oven knob", "washing machine knob", "thermostat knob", "radiator valve",
    "faucet handle", "shower handle", "light switch", "wall switch", "lamp switch",
    "power button", "microwave button", "elevator button", "remote control button",
    "keyboard key", "touchscreen", "flush button", "toilet flush lever", "power socket",
    "power plug", "trash bin pedal", "blind cord", "curtain cord",
]


# ----------------------------------------------------------------------------- file format
def rle_counts(mask_rows):
    """COCO compressed RLE "counts" string of a binary mask given as a list of rows (row-major),
    exactly as pycocotools.mask.encode (column-major runs, starting with a run of zeros)."""
    height = len(mask_rows)
    width = len(mask_rows[0]) if height else 0
    counts, current, run = [], 0, 0
    for col in range(width):
        for row in range(height):
            value = 1 if mask_rows[row][col] else 0
            if value != current:
                counts.append(run)
                current, run = value, 0
            run += 1
    counts.append(run)
    out = []
    for i, x in enumerate(counts):
        if i > 2:
            x -= counts[i - 2]
        more = True
        while more:
            c = x & 0x1F
            x >>= 5
            more = (x != -1) if (c & 0x10) else (x != 0)
            if more:
                c |= 0x20
            out.append(chr(c + 48))
    return "".join(out)


def detection_record(kind, label, score, box_xyxy, mask_rows=None, counts=None, feature=None,
                     affordance=None):
    """One detection. box_xyxy uses pixel edges ([0, W] x [0, H], like ultralytics' xyxy)."""
    assert kind in ("object", "element")
    rec = {"kind": kind, "label": label, "score": float(score),
           "box": [float(v) for v in box_xyxy]}
    if affordance:
        rec["affordance"] = affordance
    if mask_rows is not None:
        counts = rle_counts(mask_rows)
        rec["mask"] = {"size": [len(mask_rows), len(mask_rows[0])], "counts": counts}
    elif counts is not None:
        rec["mask"] = counts
    if feature is not None:
        rec["feature"] = [float(v) for v in feature]
    return rec


class DetectionsWriter:
    """Writes the header, then one line per frame; the file appears (renamed) on close()."""

    def __init__(self, path, producer, **extra):
        self.path, self.tmp = path, "%s.tmp-%d" % (path, os.getpid())
        self.f = open(self.tmp, "w", encoding="utf-8")
        header = dict(extra, format=FORMAT, version=VERSION, producer=producer)
        self.f.write(json.dumps(header, sort_keys=True) + "\n")

    def frame(self, frame_id, width, height, detections):
        for d in detections:
            x0, y0, x1, y1 = d["box"]
            d["box"] = [max(0.0, x0), max(0.0, y0), min(float(width), x1), min(float(height), y1)]
        line = {"frame_id": frame_id, "image_width": width, "image_height": height,
                "detections": [d for d in detections if d["box"][0] < d["box"][2]
                               and d["box"][1] < d["box"][3]]}
        self.f.write(json.dumps(line, sort_keys=True) + "\n")

    def close(self):
        self.f.close()
        os.replace(self.tmp, self.path)


def write_vocabulary(path, names, embeddings):
    """Writes a fungraph-namer-vocabulary file atomically (temporary file, then rename): the
    names and one embedding each, all of one length, finite and not all zero."""
    names = [str(n).strip() for n in names]
    embeddings = [[float(v) for v in e] for e in embeddings]
    if not names or len(names) != len(embeddings):
        raise ValueError("need one embedding per name (%d names, %d embeddings)"
                         % (len(names), len(embeddings)))
    if any(not n for n in names) or len(set(names)) != len(names):
        raise ValueError("names must be non-empty and distinct")
    dim = len(embeddings[0])
    for name, e in zip(names, embeddings):
        if len(e) != dim or dim == 0:
            raise ValueError("embedding of %r has length %d, expected %d" % (name, len(e), dim))
        if any(v != v or v in (float("inf"), float("-inf")) for v in e) or not any(e):
            raise ValueError("embedding of %r is not a finite, non-zero vector" % name)
    doc = {"format": VOCABULARY_FORMAT, "version": VOCABULARY_VERSION, "names": names,
           "embeddings": embeddings}
    tmp = "%s.tmp-%d" % (path, os.getpid())
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(doc, f, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def read_names(path):
    """Names, one per line; blank lines and lines starting with '#' are skipped."""
    with open(path, encoding="utf-8") as f:
        return [line.strip() for line in f if line.strip() and not line.startswith("#")]


# ----------------------------------------------------------------------------- frames
def list_frames(args):
    """(frame_id, image path) in time order, with the ids fungraph's readers use."""
    frames = []
    if args.video_dir:
        video = os.path.basename(os.path.normpath(args.video_dir))
        sub = "hires_wide" if args.stream == "hires" else "lowres_wide"
        pattern = re.compile(re.escape(video) + r"_(\d+\.\d{3})\.(jpg|png)$")
        for name in sorted(os.listdir(os.path.join(args.video_dir, sub))):
            m = pattern.match(name)
            if m:
                frames.append((m.group(1), os.path.join(args.video_dir, sub, name)))
        frames.sort(key=lambda f: float(f[0]))
    else:
        pattern = re.compile(r"frame-(\d+)\.color\.(jpg|png)$")
        for name in sorted(os.listdir(args.rgbd_folder)):
            m = pattern.match(name)
            if m:
                frames.append((m.group(1), os.path.join(args.rgbd_folder, name)))
    return frames[:: args.stride]


# ----------------------------------------------------------------------------- models
def run_models(args):
    import numpy as np  # noqa: F401 (used through the models' outputs)
    import torch
    from PIL import Image
    from ultralytics import RTDETR, SAM, YOLOWorld
    import open_clip

    device = "cuda" if torch.cuda.is_available() else "cpu"
    objects = YOLOWorld(args.yolo_world)
    with open(args.object_classes, encoding="utf-8") as f:
        object_classes = [line.strip() for line in f if line.strip()]
    objects.set_classes(object_classes)
    elements = RTDETR(args.rtdetr) if args.rtdetr else None
    sliced = None
    if elements is not None and args.sahi:
        # The paper's ST model runs with SAHI sliced inference (the sahi package).
        from sahi import AutoDetectionModel
        sliced = AutoDetectionModel.from_pretrained(
            model_type="ultralytics", model_path=args.rtdetr, confidence_threshold=args.min_score,
            device=device)
    sam = SAM(args.sam) if args.sam else None
    clip = None
    if args.clip:
        arch, pretrained = args.clip.split(":", 1)
        clip, _, preprocess = open_clip.create_model_and_transforms(arch, pretrained=pretrained,
                                                                    device=device)
        clip.eval()

    writer = DetectionsWriter(args.out, producer="scripts/detect_gpu.py",
                              models={"objects": args.yolo_world, "elements": args.rtdetr,
                                      "masks": args.sam, "features": args.clip})
    for frame_id, path in list_frames(args):
        image = Image.open(path).convert("RGB")
        width, height = image.size
        found = []  # (kind, label, score, xyxy)
        for kind, model in (("object", objects), ("element", elements)):
            if model is None:
                continue
            if kind == "element" and sliced is not None:
                found += sahi_elements(path, sliced, args)
                continue
            result = model.predict(path, conf=args.min_score, verbose=False, device=device)[0]
            names = result.names
            for xyxy, cls, conf in zip(result.boxes.xyxy.tolist(), result.boxes.cls.tolist(),
                                       result.boxes.conf.tolist()):
                found.append((kind, names[int(cls)], conf, xyxy))
        masks = [None] * len(found)
        if sam is not None and found:
            sam_result = sam(path, bboxes=[f[3] for f in found], verbose=False, device=device)[0]
            masks = [m.cpu().numpy().astype(bool) for m in sam_result.masks.data]
        features = [None] * len(found)
        if clip is not None and found:
            crops = [preprocess(image.crop(tuple(int(round(v)) for v in f[3]))) for f in found]
            with torch.no_grad():
                emb = clip.encode_image(torch.stack(crops).to(device)).float()
                emb = emb / emb.norm(dim=-1, keepdim=True)
            features = emb.cpu().tolist()
        records = []
        for (kind, label, score, xyxy), mask, feature in zip(found, masks, features):
            counts = None
            if mask is not None and mask.any():
                from pycocotools import mask as mask_utils
                rle = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))
                counts = {"size": [height, width], "counts": rle["counts"].decode("ascii")}
            records.append(detection_record(kind, label, score, xyxy, counts=counts,
                                            feature=feature))
        writer.frame(frame_id, width, height, records)
    writer.close()


def sahi_elements(path, sliced, args):
    """Element detections of one frame by SAHI: the slices of --slice px with --slice-overlap,
    plus the full frame, merged by SAHI's postprocess; (kind, label, score, xyxy) tuples."""
    from sahi.predict import get_sliced_prediction
    pred = get_sliced_prediction(
        path, sliced, slice_height=args.slice, slice_width=args.slice,
        overlap_height_ratio=args.slice_overlap, overlap_width_ratio=args.slice_overlap,
        perform_standard_pred=True, verbose=0)
    return [("element", p.category.name, p.score.value, p.bbox.to_xyxy())
            for p in pred.object_prediction_list]


def clip_text_vocabulary(args):
    """The names' CLIP text embeddings ("a photo of a <name>"), L2-normalised as the crops'."""
    import torch
    import open_clip

    device = "cuda" if torch.cuda.is_available() else "cpu"
    names = read_names(args.vocabulary) if args.vocabulary else DEFAULT_ELEMENT_VOCABULARY
    arch, pretrained = args.clip.split(":", 1)
    model, _, _ = open_clip.create_model_and_transforms(arch, pretrained=pretrained, device=device)
    model.eval()
    tokenizer = open_clip.get_tokenizer(arch)
    with torch.no_grad():
        emb = model.encode_text(tokenizer(["a photo of a " + n for n in names]).to(device)).float()
        emb = emb / emb.norm(dim=-1, keepdim=True)
    write_vocabulary(args.write_vocabulary, names, emb.cpu().tolist())


# ----------------------------------------------------------------------------- self test
def self_test(path):
    """Writes a small file with the pure-Python writer only (no models, no third-party packages);
    tests/detect/scripts_test.cpp reads it back with fungraph's C++ reader."""
    writer = DetectionsWriter(path, producer="detect_gpu.py --self-test", video="selftest")
    mask = [[0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]]
    writer.frame("3081.960", 4, 3, [
        detection_record("object", "cabinet", 0.9, [1, 0, 3, 2], mask_rows=mask,
                         feature=[0.6, 0.8]),
        detection_record("element", "hook_pull", 0.5, [0, 0, 4.2, 3], feature=[1.0, 0.0]),
    ])
    writer.frame("3082.060", 4, 3, [])
    writer.close()


def self_test_vocabulary(path):
    """Writes the default vocabulary with deterministic stand-in embeddings (no model): a one-hot
    vector per name, so name i is the closest to a feature along axis i.
    tests/graph/vocab_namer_test.cpp reads it back with fungraph's C++ reader."""
    n = len(DEFAULT_ELEMENT_VOCABULARY)
    write_vocabulary(path, DEFAULT_ELEMENT_VOCABULARY,
                     [[1.0 if k == i else 0.0 for k in range(n)] for i in range(n)])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    src = p.add_mutually_exclusive_group()
    src.add_argument("--video-dir", help="SceneFun3D video folder <root>/<visit>/<video>")
    src.add_argument("--rgbd-folder", help="7-Scenes-style folder (frame-XXXXXX.color.jpg)")
    p.add_argument("--stream", choices=["hires", "lowres"], default="hires")
    p.add_argument("--stride", type=int, default=1, help="use every N-th frame")
    p.add_argument("--yolo-world", default="yolov8x-worldv2.pt")
    p.add_argument("--object-classes", help="object vocabulary for YOLO-World, one per line")
    p.add_argument("--rtdetr", help="fine-tuned RT-DETR weights for functional elements")
    p.add_argument("--sam", default="sam2.1_b.pt", help="SAM2 weights ('' for box-only)")
    p.add_argument("--clip", default="ViT-H-14:laion2b_s32b_b79k", help="open_clip arch:weights")
    p.add_argument("--min-score", type=float, default=0.1)
    p.add_argument("--sahi", action="store_true",
                   help="elements by SAHI sliced inference (an ST model, as the paper)")
    p.add_argument("--slice", type=int, default=640, help="SAHI slice size in px (paper: 640)")
    p.add_argument("--slice-overlap", type=float, default=0.2,
                   help="SAHI slice overlap ratio (paper: 0.2)")
    p.add_argument("--out", help="detections file to write (.jsonl)")
    p.add_argument("--self-test", metavar="OUT", help="write a small file without models")
    p.add_argument("--write-vocabulary", metavar="OUT",
                   help="write the element names' CLIP text embeddings (fungraph-build --namer "
                        "vocab) instead of detections")
    p.add_argument("--vocabulary", help="names for --write-vocabulary, one per line "
                                        "(default: the built-in functional-element list)")
    p.add_argument("--self-test-vocabulary", metavar="OUT",
                   help="write the default vocabulary with stand-in embeddings, without models")
    args = p.parse_args(argv)
    if args.self_test:
        self_test(args.self_test)
        return 0
    if args.self_test_vocabulary:
        self_test_vocabulary(args.self_test_vocabulary)
        return 0
    if args.write_vocabulary:
        if ":" not in (args.clip or ""):
            p.error("--write-vocabulary needs --clip ARCH:WEIGHTS, the model of the features")
        clip_text_vocabulary(args)
        return 0
    if not (args.video_dir or args.rgbd_folder) or not args.out or not args.object_classes:
        p.error("need --video-dir or --rgbd-folder, --object-classes and --out")
    run_models(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
