#!/usr/bin/python3
"""Trains fungraph's functional-element detector on a fungraph-dataset COCO set, on the CPU.

A compact CenterNet-style detector (Zhou et al., "Objects as Points", 2019): a small convolutional
backbone with a feature pyramid fused down to stride 4, and an anchor-free head that predicts a
per-class centre heatmap, the sub-cell centre offset and the log box size. It is exported to ONNX
with the decoding built in, as a [1, 4 + nc, N] tensor of (cx, cy, w, h) in input pixels and
per-class scores: the "yolov8" layout that fungraph's OpenCV DNN detector already reads
(detect/dnn_detector.h). A 3x3 max-pool keeps only the heatmap's local maxima, so the exported
scores are CenterNet's peaks and OpenCV's NMS sees one candidate per element.

No pretrained weights and no downloads: PyTorch as Debian ships it (python3-torch), CPU only.

  /usr/bin/python3 scripts/train_detector.py train --coco T/annotations/instances_train.json \
      --images T/images/train --val-coco T/annotations/instances_val.json \
      --val-images T/images/val --input 320x240 --out runs/T --steps 3000 --seed 1
  /usr/bin/python3 scripts/train_detector.py export --checkpoint runs/T/best.pt --out models/x.onnx

Re-running `train` with the same --out resumes from its last checkpoint. Same data, seed and
--threads give the same weights. Validation writes COCO results for the held-out images and
scores them with `fungraph-eval coco` (pycocotools' numbers). Recipe and figures:
models/README.md.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

try:
    import torch
    import torch.nn as nn
    import torch.nn.functional as F
except ImportError:  # the message names the Debian package; exit 2 as a usage/setup error
    sys.exit("train_detector.py: PyTorch is missing; install Debian's python3-torch "
             "(scripts/setup.sh does) and run with /usr/bin/python3")
from PIL import Image

STRIDE = 4  # output stride of the head
PEAK_EPS = 2.0 ** -20  # exact in float32: the peak test below gives exactly 1 at a maximum
CHECKPOINT_FORMAT = "fungraph-detector-checkpoint"


def die(message, code=2):
    print("train_detector.py: " + message, file=sys.stderr)
    sys.exit(code)


# ---------------------------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------------------------

def parse_size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        die(f"--input {text!r}: expected WxH, e.g. 320x240")
    if w <= 0 or h <= 0 or w % 16 or h % 16:
        die(f"--input {text!r}: width and height must be positive multiples of 16")
    return w, h


def resize_linear(img, out_w, out_h):
    """cv::resize(INTER_LINEAR) without antialiasing, as OpenCV DNN's input path resizes, so the
    network sees the same pixels in training and in fungraph-build."""
    in_h, in_w = img.shape[:2]
    if (in_w, in_h) == (out_w, out_h):
        return img

    def taps(n_out, n_in):
        src = (np.arange(n_out) + 0.5) * (n_in / n_out) - 0.5
        src = np.clip(src, 0, n_in - 1)
        i0 = np.floor(src).astype(np.int64)
        i1 = np.minimum(i0 + 1, n_in - 1)
        return i0, i1, (src - i0).astype(np.float32)

    x0, x1, wx = taps(out_w, in_w)
    y0, y1, wy = taps(out_h, in_h)
    f = img.astype(np.float32)
    top = f[y0][:, x0] * (1 - wx)[None, :, None] + f[y0][:, x1] * wx[None, :, None]
    bot = f[y1][:, x0] * (1 - wx)[None, :, None] + f[y1][:, x1] * wx[None, :, None]
    out = top * (1 - wy)[:, None, None] + bot * wy[:, None, None]
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def letterbox(img, in_w, in_h):
    """As DnnDetector with dnn.letterbox: scale to fit, centre on grey 114. Returns the input
    image and (scale_x, scale_y, pad_x, pad_y) mapping image px to input px."""
    h, w = img.shape[:2]
    r = min(in_w / w, in_h / h)
    nw, nh = max(1, int(round(w * r))), max(1, int(round(h * r)))
    out = np.full((in_h, in_w, 3), 114, np.uint8)
    px, py = (in_w - nw) // 2, (in_h - nh) // 2
    out[py:py + nh, px:px + nw] = resize_linear(img, nw, nh)
    return out, (nw / w, nh / h, px, py)


class CocoSet:
    """A COCO detection set held in memory at network input size (uint8 HWC RGB), with boxes in
    input pixels (x0, y0, x1, y1) and 0-based class indices in the category order of the file."""

    def __init__(self, coco_path, images_dir, in_w, in_h, negative_fraction=1.0, seed=0,
                 max_images=0):
        try:
            with open(coco_path) as f:
                coco = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            die(f"{coco_path}: cannot read the COCO file ({e})", 3)
        for key in ("images", "annotations", "categories"):
            if not isinstance(coco.get(key), list):
                die(f"{coco_path}: \"{key}\" is missing or not a list (expected a COCO detection "
                    "file written by fungraph-dataset)", 3)
        cats = sorted(coco["categories"], key=lambda c: c["id"])
        self.class_names = [c["name"] for c in cats]
        self.category_ids = [c["id"] for c in cats]
        index_of = {c: i for i, c in enumerate(self.category_ids)}
        boxes_of = {}
        for a in coco["annotations"]:
            if a["category_id"] not in index_of:
                die(f"{coco_path}: annotation {a.get('id')} has unknown category_id "
                    f"{a['category_id']}", 3)
            boxes_of.setdefault(a["image_id"], []).append((a["bbox"], index_of[a["category_id"]]))
        images = sorted(coco["images"], key=lambda im: im["id"])
        rng = np.random.RandomState(seed)
        keep = []
        for im in images:  # every positive, a seeded share of the negatives
            if im["id"] in boxes_of or rng.rand() < negative_fraction:
                keep.append(im)
        if max_images and len(keep) > max_images:  # a seeded subset, in id order
            keep = [keep[i] for i in sorted(rng.choice(len(keep), max_images, replace=False))]
        if not keep:
            die(f"{coco_path}: no images to use", 3)
        self.coco_images = keep
        self.in_w, self.in_h = in_w, in_h
        self.pixels = np.zeros((len(keep), in_h, in_w, 3), np.uint8)
        self.mappings, self.boxes, self.labels = [], [], []
        for n, im in enumerate(keep):
            path = os.path.join(images_dir, im["file_name"])
            try:
                rgb = np.asarray(Image.open(path).convert("RGB"))
            except OSError as e:
                die(f"{path}: cannot read the image ({e})", 3)
            self.pixels[n], m = letterbox(rgb, in_w, in_h)
            self.mappings.append(m)
            sx, sy, px, py = m
            b = [(x * sx + px, y * sy + py, (x + w) * sx + px, (y + h) * sy + py)
                 for (x, y, w, h), _ in boxes_of.get(im["id"], [])]
            self.boxes.append(np.array(b, np.float32).reshape(-1, 4))
            self.labels.append(np.array([c for _, c in boxes_of.get(im["id"], [])], np.int64))
        self.source = coco_path

    def __len__(self):
        return len(self.coco_images)


# ---------------------------------------------------------------------------------------------
# Augmentation (numpy, seeded): flip, scale/translate, colour, noise
# ---------------------------------------------------------------------------------------------

def augment_geometry(img, boxes, labels, rng):
    """Flip and zoom one uint8 image (and its boxes) in place of the original."""
    h, w = img.shape[:2]
    boxes = boxes.copy()
    if rng.rand() < 0.5:  # horizontal flip
        img = img[:, ::-1]
        boxes[:, [0, 2]] = w - boxes[:, [2, 0]]
    # Random zoom in [0.75, 1.35] about a random centre, nearest-neighbour index maps (cheap, and
    # the elements stay sharp); boxes that lose half their area or shrink under 2 px are dropped.
    s = math.exp(rng.uniform(math.log(0.75), math.log(1.35)))
    cx, cy = rng.uniform(0.3, 0.7) * w, rng.uniform(0.3, 0.7) * h
    xs = np.floor((np.arange(w) + 0.5 - w / 2) / s + cx).astype(np.int64)
    ys = np.floor((np.arange(h) + 0.5 - h / 2) / s + cy).astype(np.int64)
    valid = ((xs >= 0) & (xs < w))[None, :] & ((ys >= 0) & (ys < h))[:, None]
    img = img[np.clip(ys, 0, h - 1)][:, np.clip(xs, 0, w - 1)]
    img[~valid] = 114
    if len(boxes):
        area0 = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
        boxes[:, [0, 2]] = (boxes[:, [0, 2]] - cx) * s + w / 2
        boxes[:, [1, 3]] = (boxes[:, [1, 3]] - cy) * s + h / 2
        boxes[:, [0, 2]] = boxes[:, [0, 2]].clip(0, w)
        boxes[:, [1, 3]] = boxes[:, [1, 3]].clip(0, h)
        bw, bh = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
        ok = (bw * bh >= 0.5 * area0 * s * s) & (bw >= 2) & (bh >= 2)
        boxes, labels = boxes[ok], labels[ok]
    return img, boxes, labels


def augment_photometric(x, rng):
    """Brightness, contrast, saturation and sensor noise on a [B, 3, H, W] batch in [0, 1]; the
    factors and the noise seed come from `rng`, so a run repeats."""
    b = x.shape[0]
    per_image = lambda lo, hi: torch.from_numpy(rng.uniform(lo, hi, b).astype(np.float32)).view(
        b, 1, 1, 1)
    x = x * per_image(0.7, 1.3) + per_image(-0.08, 0.08)
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = (x - mean) * per_image(0.7, 1.3) + mean
    grey = x.mean(dim=1, keepdim=True)
    x = (x - grey) * per_image(0.6, 1.4) + grey
    noise = torch.Generator().manual_seed(int(rng.randint(2 ** 31)))
    x = x + torch.randn(x.shape, generator=noise) * per_image(0.0, 0.025)
    return x.clamp(0, 1)


# ---------------------------------------------------------------------------------------------
# Model
# ---------------------------------------------------------------------------------------------

def conv_bn_relu(c_in, c_out, stride=1, k=3):
    return nn.Sequential(nn.Conv2d(c_in, c_out, k, stride, k // 2, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class CenterNetLite(nn.Module):
    """Backbone strides 2-4-8-16, top-down fusion to stride 4, heatmap + regression heads."""

    def __init__(self, num_classes, width=48):
        super().__init__()
        self.num_classes = num_classes
        self.s2 = nn.Sequential(conv_bn_relu(3, 16, 2), conv_bn_relu(16, 16))
        self.s4 = nn.Sequential(conv_bn_relu(16, 32, 2), conv_bn_relu(32, 32))
        self.s8 = nn.Sequential(conv_bn_relu(32, 64, 2), conv_bn_relu(64, 64))
        self.s16 = nn.Sequential(conv_bn_relu(64, 96, 2), conv_bn_relu(96, 96),
                                 conv_bn_relu(96, 96))
        self.lat16, self.lat8, self.lat4 = (nn.Conv2d(c, width, 1) for c in (96, 64, 32))
        self.fuse8 = conv_bn_relu(width, width)
        self.fuse4 = conv_bn_relu(width, width)
        self.heatmap = nn.Sequential(conv_bn_relu(width, width), nn.Conv2d(width, num_classes, 1))
        self.regress = nn.Sequential(conv_bn_relu(width, 32), nn.Conv2d(32, 4, 1))
        # Focal-loss prior: start every cell at p = 0.1 so the first steps are not swamped.
        nn.init.constant_(self.heatmap[-1].bias, -math.log((1 - 0.1) / 0.1))

    def forward(self, x):
        c4 = self.s4(self.s2(x))
        c8 = self.s8(c4)
        c16 = self.s16(c8)
        p8 = self.fuse8(F.interpolate(self.lat16(c16), scale_factor=2.0, mode="nearest")
                        + self.lat8(c8))
        p4 = self.fuse4(F.interpolate(p8, scale_factor=2.0, mode="nearest") + self.lat4(c4))
        # heatmap logits [B, nc, H/4, W/4]; regression (dx, dy, log w/4, log h/4) [B, 4, ...]
        return self.heatmap(p4), self.regress(p4)


class ExportHead(nn.Module):
    """Network + decoding: [1, 4 + nc, N] with (cx, cy, w, h) in input pixels, then the class
    scores of each cell, zero except at 3x3 local maxima of the heatmap."""

    def __init__(self, net, in_w, in_h):
        super().__init__()
        self.net = net
        gw, gh = in_w // STRIDE, in_h // STRIDE
        gy, gx = torch.meshgrid(torch.arange(gh, dtype=torch.float32),
                                torch.arange(gw, dtype=torch.float32), indexing="ij")
        self.register_buffer("grid_x", gx.reshape(1, 1, gh, gw))
        self.register_buffer("grid_y", gy.reshape(1, 1, gh, gw))
        self.n = gw * gh
        self.batched = False  # export: a constant [1, ...] shape, which OpenCV's importer wants

    def forward(self, x):
        logits, reg = self.net(x)
        score = torch.sigmoid(logits)
        # Exactly 1 where score equals its 3x3 maximum, < 1 within PEAK_EPS of it, 0 elsewhere:
        # Relu / Sub / Add / Mul only, all in OpenCV 4.6's ONNX importer (Equal is not).
        peak = torch.relu(score - F.max_pool2d(score, 3, 1, 1) + PEAK_EPS) * (1.0 / PEAK_EPS)
        cx = (self.grid_x + 0.5 + reg[:, 0:1]) * STRIDE
        cy = (self.grid_y + 0.5 + reg[:, 1:2]) * STRIDE
        w = torch.exp(reg[:, 2:3]) * STRIDE
        h = torch.exp(reg[:, 3:4]) * STRIDE
        out = torch.cat([cx, cy, w, h, score * peak], dim=1)
        return out.reshape(x.shape[0] if self.batched else 1, 4 + self.net.num_classes, self.n)


# ---------------------------------------------------------------------------------------------
# Targets and loss (CenterNet)
# ---------------------------------------------------------------------------------------------

def gaussian_radius(h, w, min_overlap=0.7):
    """CenterNet's radius (its code, the three quadratic cases halved as it does): how far a
    centre may move while a box of this size keeps IoU >= min_overlap with the ground truth."""
    r = []
    for a, b, c in ((1, h + w, w * h * (1 - min_overlap) / (1 + min_overlap)),
                    (4, 2 * (h + w), (1 - min_overlap) * w * h),
                    (4 * min_overlap, -2 * min_overlap * (h + w), (min_overlap - 1) * w * h)):
        r.append((b + math.sqrt(max(0.0, b * b - 4 * a * c))) / 2)
    return max(0.0, min(r))


def make_targets(boxes_list, labels_list, nc, gh, gw):
    b = len(boxes_list)
    heat = np.zeros((b, nc, gh, gw), np.float32)
    reg = np.zeros((b, 4, gh, gw), np.float32)
    mask = np.zeros((b, gh, gw), np.float32)
    ys, xs = np.mgrid[0:gh, 0:gw]
    for i, (boxes, labels) in enumerate(zip(boxes_list, labels_list)):
        for (x0, y0, x1, y1), c in zip(boxes, labels):
            w, h = (x1 - x0) / STRIDE, (y1 - y0) / STRIDE
            if w <= 0 or h <= 0:
                continue
            cx, cy = (x0 + x1) / 2 / STRIDE - 0.5, (y0 + y1) / 2 / STRIDE - 0.5
            ix, iy = int(np.clip(round(cx), 0, gw - 1)), int(np.clip(round(cy), 0, gh - 1))
            sigma = (2 * max(0, int(gaussian_radius(h, w))) + 1) / 6
            g = np.exp(-((xs - ix) ** 2 + (ys - iy) ** 2) / (2 * sigma * sigma))
            heat[i, c] = np.maximum(heat[i, c], g)
            heat[i, c, iy, ix] = 1.0
            reg[i, :, iy, ix] = (cx - ix, cy - iy, math.log(w), math.log(h))
            mask[i, iy, ix] = 1.0
    return torch.from_numpy(heat), torch.from_numpy(reg), torch.from_numpy(mask)


def centernet_loss(logits, reg_pred, heat, reg, mask):
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = heat.eq(1).float()
    neg_w = (1 - heat) ** 4
    pos_loss = (torch.log(p) * (1 - p) ** 2 * pos).sum()
    neg_loss = (torch.log(1 - p) * p ** 2 * neg_w * (1 - pos)).sum()
    n = pos.sum().clamp(min=1)
    heat_loss = -(pos_loss + neg_loss) / n
    m = mask.unsqueeze(1)
    reg_loss = (F.l1_loss(reg_pred * m, reg * m, reduction="sum") / (4 * mask.sum().clamp(min=1)))
    return heat_loss + reg_loss, heat_loss.item(), reg_loss.item()


# ---------------------------------------------------------------------------------------------
# Validation: COCO results scored by fungraph-eval coco
# ---------------------------------------------------------------------------------------------

def nms(boxes, scores, iou):
    order = np.argsort(-scores, kind="stable")
    keep = []
    while order.size:
        i = order[0]
        keep.append(i)
        xx0 = np.maximum(boxes[i, 0], boxes[order[1:], 0])
        yy0 = np.maximum(boxes[i, 1], boxes[order[1:], 1])
        xx1 = np.minimum(boxes[i, 2], boxes[order[1:], 2])
        yy1 = np.minimum(boxes[i, 3], boxes[order[1:], 3])
        inter = np.clip(xx1 - xx0, 0, None) * np.clip(yy1 - yy0, 0, None)
        area = lambda b: (b[..., 2] - b[..., 0]) * (b[..., 3] - b[..., 1])
        ov = inter / np.maximum(area(boxes[i]) + area(boxes[order[1:]]) - inter, 1e-9)
        order = order[1:][ov <= iou]
    return keep


@torch.no_grad()
def coco_results(head, data, min_score=0.01, nms_iou=0.45, max_per_image=100, batch=16):
    head.eval()
    results = []
    nc = head.net.num_classes
    head.batched = True
    for start in range(0, len(data), batch):
        x = torch.from_numpy(data.pixels[start:start + batch]).permute(0, 3, 1, 2).float() / 255
        outs = head(x.contiguous(memory_format=torch.channels_last)).numpy()
        for k in range(x.shape[0]):
            out = outs[k]  # [4 + nc, N]
            n = start + k
            sx, sy, px, py = data.mappings[n]
            im = data.coco_images[n]
            cand_boxes, cand_scores, cand_cls = [], [], []
            for c in range(nc):
                sel = np.nonzero(out[4 + c] >= min_score)[0]
                if not sel.size:
                    continue
                cx, cy, w, h = out[0, sel], out[1, sel], out[2, sel], out[3, sel]
                b = np.stack([(cx - w / 2 - px) / sx, (cy - h / 2 - py) / sy,
                              (cx + w / 2 - px) / sx, (cy + h / 2 - py) / sy], 1)
                b[:, [0, 2]] = b[:, [0, 2]].clip(0, im["width"])
                b[:, [1, 3]] = b[:, [1, 3]].clip(0, im["height"])
                s = out[4 + c, sel]
                for i in nms(b, s, nms_iou):
                    cand_boxes.append(b[i]), cand_scores.append(s[i]), cand_cls.append(c)
            for i in np.argsort(-np.array(cand_scores), kind="stable")[:max_per_image]:
                x0, y0, x1, y1 = (float(v) for v in cand_boxes[i])
                results.append({"image_id": im["id"],
                                "category_id": data.category_ids[cand_cls[i]],
                                "bbox": [round(x0, 2), round(y0, 2), round(x1 - x0, 2),
                                         round(y1 - y0, 2)],
                                "score": round(float(cand_scores[i]), 5)})
    head.batched = False
    return results


def write_json_atomic(path, value):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f)
    os.replace(tmp, path)


def validate(head, data, out_dir, tag, eval_bin):
    """COCO mAP of `data` through fungraph-eval coco; returns (mAP50:95, mAP50)."""
    gt_path = os.path.join(out_dir, "val_gt.json")
    if not os.path.exists(gt_path):  # the validation images this run uses (a subset may be)
        with open(data.source) as f:
            coco = json.load(f)
        ids = {im["id"] for im in data.coco_images}
        coco["images"] = [im for im in coco["images"] if im["id"] in ids]
        coco["annotations"] = [a for a in coco["annotations"] if a["image_id"] in ids]
        write_json_atomic(gt_path, coco)
    res_path = os.path.join(out_dir, f"val_results_{tag}.json")
    write_json_atomic(res_path, coco_results(head, data))
    score_path = os.path.join(out_dir, f"val_score_{tag}.json")
    cmd = [eval_bin, "coco", "--gt", gt_path, "--results", res_path, "--out", score_path,
           "--overwrite", "--log-level", "warn"]
    try:
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    except (OSError, subprocess.CalledProcessError) as e:
        die(f"validation: {' '.join(cmd)} failed ({e}); build fungraph (scripts/setup.sh) or "
            "pass --eval-bin", 4)
    with open(score_path) as f:
        score = json.load(f)
    return score["map"], score["map50"]


# ---------------------------------------------------------------------------------------------
# Training loop
# ---------------------------------------------------------------------------------------------

def progress(step, total, start_step, t0, batch, text):
    done = step - start_step
    rate = done / max(time.time() - t0, 1e-9)
    text += f" {rate * batch:.1f} img/s"
    eta = (total - step) / rate if rate > 0 else 0
    bar = "#" * int(30 * step / total)
    print(f"\r[train] {step}/{total} |{bar:<30}| {100 * step / total:5.1f}% {text} "
          f"ETA {int(eta // 3600)}:{int(eta % 3600 // 60):02d}:{int(eta % 60):02d}",
          end="", file=sys.stderr, flush=True)


def save_checkpoint(path, state):
    tmp = path + ".tmp"
    torch.save(state, tmp)
    os.replace(tmp, path)


def train(args):
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    torch.use_deterministic_algorithms(True)
    in_w, in_h = parse_size(args.input)
    os.makedirs(args.out, exist_ok=True)
    t_load = time.time()
    data = CocoSet(args.coco, args.images, in_w, in_h, args.negative_fraction, args.seed,
                   args.max_images)
    val = None
    if args.val_coco:
        val = CocoSet(args.val_coco, args.val_images or os.path.dirname(args.val_coco), in_w, in_h,
                      1.0, args.seed, args.val_max_images)
        if val.class_names != data.class_names:
            die(f"{args.val_coco}: classes {val.class_names} differ from {args.coco}'s "
                f"{data.class_names}", 3)
    print(f"[train] {len(data)} training images, {sum(len(b) for b in data.boxes)} boxes, "
          f"classes {data.class_names}; {len(val) if val else 0} validation images "
          f"(loaded in {time.time() - t_load:.0f} s)", file=sys.stderr)

    # channels_last: oneDNN's fast convolution path on the CPU (about 2x here)
    net = CenterNetLite(len(data.class_names)).to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=1e-4)
    # What the weights depend on; --stop-after, --export and --eval-bin do not change them.
    recipe = {k: v for k, v in vars(args).items()
              if k not in ("func", "command", "stop_after", "export", "eval_bin")}
    last_path = os.path.join(args.out, "last.pt")
    step, best, history, train_s = 0, -1.0, [], 0.0
    rng = np.random.RandomState(args.seed)
    order, cursor = rng.permutation(len(data)), 0
    if os.path.exists(last_path):
        ck = torch.load(last_path)
        if ck.get("format") != CHECKPOINT_FORMAT:
            die(f"{last_path}: not a fungraph detector checkpoint", 3)
        if ck["recipe"] != recipe:
            changed = sorted(k for k in recipe if ck["recipe"].get(k) != recipe[k])
            die(f"{last_path}: written with other options ({', '.join(changed)}); use another "
                "--out or the same options", 2)
        net.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        step, best, history, train_s = ck["step"], ck["best"], ck["history"], ck["train_s"]
        rng.set_state(ck["numpy_rng"])
        torch.set_rng_state(ck["torch_rng"])
        order, cursor = np.array(ck["order"]), ck["cursor"]
        print(f"[train] resuming {last_path} at step {step}", file=sys.stderr)

    gh, gw = in_h // STRIDE, in_w // STRIDE
    head = ExportHead(net, in_w, in_h)
    t0, start_step = time.time(), step

    def state():
        return {"format": CHECKPOINT_FORMAT, "model": net.state_dict(),
                "optimizer": opt.state_dict(), "step": step, "best": best, "history": history,
                "train_s": train_s, "recipe": recipe, "class_names": data.class_names,
                "input": [in_w, in_h], "numpy_rng": rng.get_state(),
                "torch_rng": torch.get_rng_state(), "order": order.tolist(), "cursor": cursor}

    while step < args.steps:
        net.train()
        t_step = time.time()
        idx = []
        while len(idx) < args.batch:  # seeded epochs: a permutation, then the next one
            if cursor == len(order):
                order, cursor = rng.permutation(len(data)), 0
            idx.append(order[cursor])
            cursor += 1
        imgs, boxes, labels = [], [], []
        for i in idx:
            im, b, l = augment_geometry(data.pixels[i], data.boxes[i], data.labels[i], rng)
            imgs.append(im), boxes.append(b), labels.append(l)
        x = torch.from_numpy(np.stack(imgs)).permute(0, 3, 1, 2).float() / 255
        x = augment_photometric(x, rng).contiguous(memory_format=torch.channels_last)
        heat, reg, mask = make_targets(boxes, labels, len(data.class_names), gh, gw)
        lr = args.lr * (min(1.0, (step + 1) / args.warmup) *
                        0.5 * (1 + math.cos(math.pi * step / args.steps)))
        for g in opt.param_groups:
            g["lr"] = lr
        logits, reg_pred = net(x)
        loss, lh, lr_ = centernet_loss(logits, reg_pred, heat, reg, mask)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        train_s += time.time() - t_step
        progress(step, args.steps, start_step, t0, args.batch, f"loss {lh:.3f}+{lr_:.3f}")
        if step % args.val_every == 0 or step == args.steps:
            entry = {"step": step, "loss_heatmap": lh, "loss_regression": lr_,
                     "train_s": round(train_s, 1)}
            if val is not None:
                m, m50 = validate(head, val, args.out, "last", args.eval_bin)
                entry.update({"val_mAP50_95": m, "val_mAP50": m50})
                print(f"\n[train] step {step}: val mAP50:95 {m:.4f}, mAP50 {m50:.4f}",
                      file=sys.stderr)
            history.append(entry)
            score = entry.get("val_mAP50_95", -float(step))
            if val is None or score > best:
                best = score
                save_checkpoint(os.path.join(args.out, "best.pt"), state())
            save_checkpoint(last_path, state())
            write_json_atomic(os.path.join(args.out, "history.json"), history)
        elif args.stop_after and step - start_step >= args.stop_after:
            save_checkpoint(last_path, state())
        if args.stop_after and step - start_step >= args.stop_after and step < args.steps:
            print(f"\n[train] stopped after {args.stop_after} steps at step {step} "
                  f"(--stop-after); run the same command again to resume", file=sys.stderr)
            return
    print(f"\n[train] done: {step} steps, {train_s / 60:.1f} min of training, best "
          f"val mAP50:95 {best:.4f}; checkpoints in {args.out}", file=sys.stderr)
    if args.export:
        export_onnx(os.path.join(args.out, "best.pt"), args.export)


def export_onnx(checkpoint, out_path, opset=11):
    ck = torch.load(checkpoint)
    if ck.get("format") != CHECKPOINT_FORMAT:
        die(f"{checkpoint}: not a fungraph detector checkpoint", 3)
    in_w, in_h = ck["input"]
    net = CenterNetLite(len(ck["class_names"]))
    net.load_state_dict(ck["model"])
    net.eval()
    head = ExportHead(net, in_w, in_h).eval()
    tmp = out_path + ".tmp"
    torch.onnx.export(head, torch.zeros(1, 3, in_h, in_w), tmp, opset_version=opset,
                      input_names=["images"], output_names=["output"], do_constant_folding=True)
    os.replace(tmp, out_path)
    names = os.path.splitext(out_path)[0] + ".names"
    with open(names + ".tmp", "w") as f:
        f.write("\n".join(ck["class_names"]) + "\n")
    os.replace(names + ".tmp", names)
    print(f"[export] {out_path} ({os.path.getsize(out_path) / 1e6:.2f} MB, input {in_w}x{in_h}, "
          f"opset {opset}), classes in {names}", file=sys.stderr)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train (resumes --out's last checkpoint)")
    t.add_argument("--coco", required=True, help="training COCO file (fungraph-dataset)")
    t.add_argument("--images", required=True, help="folder its file_names are relative to")
    t.add_argument("--val-coco", default="", help="held-out COCO file (validation)")
    t.add_argument("--val-images", default="", help="folder of the held-out images")
    t.add_argument("--out", required=True, help="run folder: checkpoints, history, val scores")
    t.add_argument("--input", default="320x240", help="network input WxH (multiples of 16)")
    t.add_argument("--steps", type=int, default=3000, help="optimizer steps")
    t.add_argument("--batch", type=int, default=16)
    t.add_argument("--lr", type=float, default=2e-3)
    t.add_argument("--warmup", type=int, default=100, help="linear warm-up steps")
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--threads", type=int, default=2, help="CPU threads (same threads, same bytes)")
    t.add_argument("--negative-fraction", type=float, default=1.0,
                   help="share of images without elements kept (slices are mostly empty)")
    t.add_argument("--max-images", type=int, default=0, help="a seeded subset of N images (0: all)")
    t.add_argument("--val-max-images", type=int, default=0, help="validate on a seeded subset of N")
    t.add_argument("--val-every", type=int, default=500, help="validate and checkpoint every N")
    t.add_argument("--eval-bin", default="build/bin/fungraph-eval", help="fungraph-eval binary")
    t.add_argument("--stop-after", type=int, default=0,
                   help="checkpoint and stop after N steps of this run (a time-limited job); "
                        "the same command resumes")
    t.add_argument("--export", default="", help="export best.pt to this ONNX file at the end")
    t.set_defaults(func=train)
    e = sub.add_parser("export", help="export a checkpoint to ONNX (+ .names)")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--out", required=True, help="X.onnx; the class list goes to X.names")
    e.add_argument("--opset", type=int, default=11)
    e.set_defaults(func=lambda a: export_onnx(a.checkpoint, a.out, a.opset))
    args = p.parse_args()
    if args.command == "train":
        for name in ("steps", "batch", "threads", "val_every", "warmup"):
            if getattr(args, name) <= 0:
                die(f"--{name.replace('_', '-')} {getattr(args, name)}: expected > 0")
        if args.stop_after < 0:
            die(f"--stop-after {args.stop_after}: expected >= 0")
        if not 0 <= args.negative_fraction <= 1:
            die(f"--negative-fraction {args.negative_fraction}: expected a value in [0, 1]")
    args.func(args)


if __name__ == "__main__":
    main()
