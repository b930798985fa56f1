#include "fungraph/detect/oracle.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "fungraph/core/camera.h"
#include "fungraph/core/error.h"
#include "fungraph/core/random.h"
#include "fungraph/io/synthetic_gt.h"

namespace fungraph::detect {

const OptionTable<OracleOptions>& OracleOptions::Table() {
  using O = OracleOptions;
  static const OptionTable<O> t(
      "oracle",
      {Opt("seed", &O::seed, "", "seed of the noise model (per frame: Rng(seed, frame_idx))"),
       Opt("objects", &O::objects, "", "emit object detections"),
       Opt("elements", &O::elements, "", "emit functional-element detections"),
       Opt("masks", &O::masks, "", "emit masks (false: box-only detections)"),
       Opt("feature_dim", &O::feature_dim, "", "length of the feature vectors (0: none)",
           InRange(0, 4096)),
       Opt("object_min_visible_fraction", &O::object_min_visible_fraction, "",
           "min fraction of an object's scan points visible in the frame", InRange(0.0, 1.0)),
       Opt("object_min_mask_px", &O::object_min_mask_px, "px^2",
           "min mask area of an object (3dod boxes)", InRange(0.0, 1e8)),
       Opt("point_spacing_m", &O::point_spacing_m, "m",
           "scan point spacing; masks close gaps up to twice its projection", InRange(0.0, 1.0)),
       Opt("miss_rate", &O::miss_rate, "", "probability a true detection is dropped",
           InRange(0.0, 1.0)),
       Opt("label_confusion", &O::label_confusion, "",
           "probability a detection gets another label of its kind", InRange(0.0, 1.0)),
       Opt("box_jitter", &O::box_jitter, "",
           "sigma of each box edge as a fraction of the box width / height", InRange(0.0, 1.0)),
       Opt("mask_dilate_px", &O::mask_dilate_px, "px", "dilate (> 0) or erode (< 0) every mask",
           InRange(-100, 100)),
       Opt("mask_morph_sigma_px", &O::mask_morph_sigma_px, "px",
           "sigma of a random per-detection dilation / erosion", InRange(0.0, 100.0)),
       Opt("score_min", &O::score_min, "", "true detections' scores ~ U(score_min, score_max)",
           InRange(0.0, 1.0)),
       Opt("score_max", &O::score_max, "", "see score_min", InRange(0.0, 1.0)),
       Opt("false_positives_per_frame", &O::false_positives_per_frame, "",
           "mean number of random false detections per frame", InRange(0.0, 1000.0)),
       Opt("fp_score_min", &O::fp_score_min, "", "false positives' scores ~ U(min, max)",
           InRange(0.0, 1.0)),
       Opt("fp_score_max", &O::fp_score_max, "", "see fp_score_min", InRange(0.0, 1.0)),
       Opt("fp_min_size_ratio", &O::fp_min_size_ratio, "",
           "false positives' min box size as a fraction of the image size", InRange(0.0, 1.0)),
       Opt("fp_max_size_ratio", &O::fp_max_size_ratio, "", "see fp_min_size_ratio",
           InRange(0.0, 1.0)),
       Opt("feature_noise", &O::feature_noise, "",
           "norm of the Gaussian noise added to the unit label embedding", InRange(0.0, 100.0))},
      // The U(min, max) bounds.
      {NotAbove("score_min", "score_max"), NotAbove("fp_score_min", "fp_score_max"),
       NotAbove("fp_min_size_ratio", "fp_max_size_ratio")});
  return t;
}

namespace {

uint64_t Fnv1a(const std::string& s) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

// Depth at an image pixel, the depth image possibly being of another size (centres at integers).
float DepthAt(const cv::Mat& depth_m, int width, int height, int col, int row) {
  if (depth_m.cols == width && depth_m.rows == height) return depth_m.ptr<float>(row)[col];
  const double sx = static_cast<double>(depth_m.cols) / width;
  const double sy = static_cast<double>(depth_m.rows) / height;
  const int dc = std::clamp(PixelIndex((col + 0.5) * sx - 0.5), 0, depth_m.cols - 1);
  const int dr = std::clamp(PixelIndex((row + 0.5) * sy - 0.5), 0, depth_m.rows - 1);
  return depth_m.ptr<float>(dr)[dc];
}

cv::Mat Disk(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

// Visible scan-point pixels -> a solid mask: projected points of a 5 mm scan leave gaps of a few
// pixels at close range, which a closing of about the projected point spacing fills.
cv::Mat DensifiedMask(const std::vector<Eigen::Vector2i>& pixels, const FrameInfo& info,
                      const cv::Mat& depth_m, double point_spacing_m) {
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  cv::Mat mask = cv::Mat::zeros(h, w, CV_8UC1);
  std::vector<float> z;
  z.reserve(pixels.size());
  for (const auto& p : pixels) {
    mask.ptr<uint8_t>(p.y())[p.x()] = 255;
    const float d = DepthAt(depth_m, w, h, p.x(), p.y());
    if (d > 0 && std::isfinite(d)) z.push_back(d);
  }
  if (z.empty() || point_spacing_m <= 0) return mask;
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  const double spacing_px = point_spacing_m * info.intrinsics.fx / z[z.size() / 2];
  // Radius = one spacing: closes gaps up to twice the spacing, which covers the diagonal of the
  // point grid and surfaces seen obliquely (their projected spacing grows by 1 / cos(angle)).
  const int radius = std::min(50, static_cast<int>(std::ceil(spacing_px)));
  // A square closes the diagonal gaps of a point grid too (a disk of radius 1 is a cross).
  if (radius >= 1)
    cv::morphologyEx(
        mask, mask, cv::MORPH_CLOSE,
        cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1)));
  return mask;
}

// Bounding box of a mask's pixels in the centres-at-integers convention; empty if no pixel.
Box2d RectBox(const cv::Rect& r) {
  if (r.area() == 0) return {};
  return {r.x - 0.5, r.y - 0.5, r.x + r.width - 0.5, r.y + r.height - 0.5};
}

Box2d MaskBox(const cv::Mat& mask) { return RectBox(cv::boundingRect(mask)); }

Box2d ClipToImage(const Box2d& b, int width, int height) {
  return {std::clamp(b.x_min, -0.5, width - 0.5), std::clamp(b.y_min, -0.5, height - 0.5),
          std::clamp(b.x_max, -0.5, width - 0.5), std::clamp(b.y_max, -0.5, height - 0.5)};
}

// Pixel index range [lo, hi) whose centres lie in [a, b).
std::pair<int, int> PixelRange(double a, double b, int n) {
  return {std::clamp(static_cast<int>(std::ceil(a)), 0, n),
          std::clamp(static_cast<int>(std::ceil(b)), 0, n)};
}

std::vector<float> NoisyFeature(const std::string& label, const OracleOptions& o, Rng& rng) {
  std::vector<float> f = LabelEmbedding(label, o.feature_dim);
  if (f.empty() || o.feature_noise <= 0) return f;
  const double sigma = o.feature_noise / std::sqrt(static_cast<double>(o.feature_dim));
  double norm2 = 0;
  for (float& v : f) {
    v = static_cast<float>(v + rng.Normal(0.0, sigma));
    norm2 += static_cast<double>(v) * v;
  }
  const double inv = norm2 > 0 ? 1.0 / std::sqrt(norm2) : 0.0;
  for (float& v : f) v = static_cast<float>(v * inv);
  return f;
}

}  // namespace

std::vector<float> LabelEmbedding(const std::string& label, int dim) {
  std::vector<float> f(static_cast<size_t>(std::max(0, dim)));
  if (f.empty()) return f;
  Rng rng(Fnv1a(label), 0x6c6162656cull);
  double norm2 = 0;
  for (float& v : f) {
    v = static_cast<float>(rng.Normal());
    norm2 += static_cast<double>(v) * v;
  }
  const double inv = 1.0 / std::sqrt(norm2);
  for (float& v : f) v = static_cast<float>(v * inv);
  return f;
}

PointSetBlocks OracleBlocks(const OracleGroundTruth& gt) {
  std::vector<std::span<const uint32_t>> sets;
  for (const auto& obj : gt.scan_objects) sets.emplace_back(obj.scan_indices);
  for (const auto& a : gt.annotations.annotations) sets.emplace_back(a.indices);
  return PointSetBlocks(gt.scan_points_world, sets);
}

std::vector<GroundTruthInstance> GroundTruthInFrame(const OracleGroundTruth& gt,
                                                    const FrameInfo& info, const cv::Mat& depth_m,
                                                    const cv::Mat& instance_ids,
                                                    const dataset::ProjectionOptions& projection,
                                                    const OracleOptions& options) {
  return GroundTruthInFrame(gt, OracleBlocks(gt), info, depth_m, instance_ids, projection, options);
}

namespace {

void CheckInstanceImage(const OracleGroundTruth& gt, const FrameInfo& info,
                        const cv::Mat& instance_ids) {
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  if (!instance_ids.empty() &&
      (instance_ids.cols != w || instance_ids.rows != h || instance_ids.type() != CV_16UC1))
    ThrowBadInput(
        gt.source,
        "instance-id image of frame " + info.frame_id + " must be uint16 of the frame size",
        std::to_string(instance_ids.cols) + "x" + std::to_string(instance_ids.rows),
        "expected " + std::to_string(w) + "x" + std::to_string(h));
}

// Objects of a synthetic scene: the scan objects whose projection passes the object thresholds,
// masked by their instance ids (with their parts') or, without those, by their visible points.
void AddScanObjects(const OracleGroundTruth& gt, const PointSetBlocks& blocks,
                    const FrameCull& cull, const FrameInfo& info, const cv::Mat& depth_m,
                    const InstanceIndex& instances, const dataset::ProjectionOptions& projection,
                    const OracleOptions& options, std::vector<GroundTruthInstance>& out) {
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  const double min_area_px2 =
      gt.scan_objects.empty() ? 0.0 : dataset::MinBoxAreaPx2(projection, w, h);
  std::vector<uint16_t> ids;
  for (size_t k = 0; k < gt.scan_objects.size(); ++k) {
    const auto& obj = gt.scan_objects[k];
    ids.assign(1, obj.instance_id);
    ids.insert(ids.end(), obj.part_instance_ids.begin(), obj.part_instance_ids.end());
    // Pixels are needed only for a mask without instance ids; ask for them then.
    const bool has_instance_mask = instances.Bounds(ids).area() > 0;
    const auto p = blocks.Project(k, gt.scan_points_world, info, depth_m, projection, cull,
                                  /*want_pixels=*/!has_instance_mask);
    if (p.num_visible == 0 || p.box_px.area() < min_area_px2 ||
        p.visible_fraction < options.object_min_visible_fraction)
      continue;
    GroundTruthInstance g{DetectionKind::kObject, obj.label, std::nullopt, p.box_px, {}, {}};
    if (has_instance_mask) {
      g.mask = instances.Mask(ids);
      g.mask_bounds = instances.Bounds(ids);
      g.box_px = RectBox(g.mask_bounds);
    } else {
      g.mask = DensifiedMask(p.visible_pixels, info, depth_m, options.point_spacing_m);
    }
    out.push_back(std::move(g));
  }
}

// Objects of a real scene: its 3dod boxes; the mask holds the pixels whose depth back-projects
// inside the box.
void AddBoxObjects(const OracleGroundTruth& gt, const FrameInfo& info, const cv::Mat& depth_m,
                   const dataset::ProjectionOptions& projection, const OracleOptions& options,
                   std::vector<GroundTruthInstance>& out) {
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  const Eigen::Isometry3d cam_from_world = info.world_from_cam.inverse();
  for (const auto& obj : gt.box_objects) {
    Box2d corner_box{1e300, 1e300, -1e300, -1e300};
    bool all_in_front = true;
    for (const auto& c : obj.box.Corners()) {
      const Eigen::Vector3d pc = cam_from_world * c;
      if (pc.z() <= projection.min_depth_m) {
        all_in_front = false;
        break;
      }
      const Eigen::Vector2d uv = ProjectToPixel(info.intrinsics, pc);
      corner_box = {std::min(corner_box.x_min, uv.x()), std::min(corner_box.y_min, uv.y()),
                    std::max(corner_box.x_max, uv.x()), std::max(corner_box.y_max, uv.y())};
    }
    const Box2d region =
        all_in_front ? ClipToImage(corner_box, w, h) : Box2d{-0.5, -0.5, w - 0.5, h - 0.5};
    if (region.empty()) continue;
    cv::Mat mask = cv::Mat::zeros(h, w, CV_8UC1);
    const auto [c0, c1] = PixelRange(region.x_min, region.x_max, w);
    const auto [r0, r1] = PixelRange(region.y_min, region.y_max, h);
    const double margin_m = projection.depth_tolerance_m * 0.5;
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) {
        const float d = DepthAt(depth_m, w, h, c, r);
        if (!(d > 0) || !std::isfinite(d)) continue;
        const Eigen::Vector3d pw = info.world_from_cam * BackProject(info.intrinsics, c, r, d);
        if (obj.box.Contains(pw, margin_m)) mask.ptr<uint8_t>(r)[c] = 255;
      }
    if (cv::countNonZero(mask) < std::max(1.0, options.object_min_mask_px)) continue;
    GroundTruthInstance g{DetectionKind::kObject,
                          obj.label,
                          std::nullopt,
                          all_in_front ? region : MaskBox(mask),
                          mask,
                          {}};
    out.push_back(std::move(g));
  }
}

// Functional elements: the annotations that pass the projection thresholds (as
// dataset::ProjectAnnotations decides), masked by their instance id or their visible points.
void AddElements(const OracleGroundTruth& gt, const PointSetBlocks& blocks, const FrameCull& cull,
                 const FrameInfo& info, const cv::Mat& depth_m, const InstanceIndex& instances,
                 const dataset::ProjectionOptions& projection, const OracleOptions& options,
                 std::vector<GroundTruthInstance>& out) {
  const auto& annotations = gt.annotations.annotations;
  for (size_t i = 0; i < annotations.size(); ++i) {
    const Annotation& a = annotations[i];
    if (!a.label || *a.label == Affordance::kExclude) continue;
    const uint16_t id = i < gt.element_instance_ids.size() ? gt.element_instance_ids[i] : 0;
    const bool has_instance_mask = instances.Count(id) > 0;
    const auto p = blocks.Project(gt.scan_objects.size() + i, gt.scan_points_world, info, depth_m,
                                  projection, cull, /*want_pixels=*/!has_instance_mask);
    if (!dataset::PassesThresholds(p, projection, info.intrinsics.width, info.intrinsics.height))
      continue;
    const Affordance label = *a.label;
    GroundTruthInstance g{
        DetectionKind::kElement, std::string(AffordanceName(label)), label, p.box_px, {}, {}};
    if (has_instance_mask) {
      const std::array<uint16_t, 1> one{id};
      g.mask = instances.Mask(one);
      g.mask_bounds = instances.Bounds(one);
      g.box_px = RectBox(g.mask_bounds);
    } else {
      g.mask = DensifiedMask(p.visible_pixels, info, depth_m, options.point_spacing_m);
    }
    out.push_back(std::move(g));
  }
}

}  // namespace

std::vector<GroundTruthInstance> GroundTruthInFrame(const OracleGroundTruth& gt,
                                                    const PointSetBlocks& blocks,
                                                    const FrameInfo& info, const cv::Mat& depth_m,
                                                    const cv::Mat& instance_ids,
                                                    const dataset::ProjectionOptions& projection,
                                                    const OracleOptions& options) {
  CheckInstanceImage(gt, info, instance_ids);
  if (blocks.num_sets() != gt.scan_objects.size() + gt.annotations.annotations.size())
    throw std::logic_error("GroundTruthInFrame: blocks of another scene (" +
                           std::to_string(blocks.num_sets()) + " point sets) for " + gt.source);
  // The depth image is checked as projecting any set would (culled blocks never reach it).
  if ((options.objects && !gt.scan_objects.empty()) ||
      (options.elements && !gt.annotations.annotations.empty()))
    dataset::ProjectPointSet(gt.scan_points_world, {}, info, depth_m, projection);
  const InstanceIndex instances(instance_ids);
  const FrameCull cull(info, depth_m, projection);
  std::vector<GroundTruthInstance> out;
  if (options.objects) {
    AddScanObjects(gt, blocks, cull, info, depth_m, instances, projection, options, out);
    AddBoxObjects(gt, info, depth_m, projection, options, out);
  }
  if (options.elements)
    AddElements(gt, blocks, cull, info, depth_m, instances, projection, options, out);
  return out;
}

namespace {

// Whether `bounds` is known (not empty) and lies inside `roi`.
bool KnownInside(const cv::Rect& bounds, const cv::Rect& roi) {
  return !bounds.empty() && (bounds & roi) == bounds;
}

// `mask` with every pixel outside `roi` cleared, as a new width x height image would hold it:
// cleared in place when `mask` owns its buffer alone and is that image (the oracle's own truth),
// else copied into a new one. Nothing to clear when `bounds` (of the nonzero pixels, or empty
// when not known) lies inside `roi`.
cv::Mat MaskInsideBox(cv::Mat mask, const cv::Rect& roi, const cv::Rect& bounds, int width,
                      int height) {
  const bool sole_full_frame = mask.u != nullptr && mask.u->refcount == 1 && mask.isContinuous() &&
                               mask.type() == CV_8UC1 && mask.cols == width && mask.rows == height;
  if (sole_full_frame && KnownInside(bounds, roi)) return mask;
  if (!sole_full_frame) {
    cv::Mat out = cv::Mat::zeros(height, width, CV_8UC1);
    mask(roi).copyTo(out(roi));
    return out;
  }
  const int x1 = roi.x + roi.width, y1 = roi.y + roi.height;
  mask.rowRange(0, roi.y).setTo(0);
  mask.rowRange(y1, height).setTo(0);
  mask(cv::Rect(0, roi.y, roi.x, roi.height)).setTo(0);
  mask(cv::Rect(x1, roi.y, width - x1, roi.height)).setTo(0);
  return mask;
}

// A noisy copy of true instance `g` (instance `index` of the frame), or nothing when the noise
// drops it: missed, box jittered out of the image, or a mask with nothing left inside the box.
// Takes `g.mask` (the detection reuses its buffer when nothing else shares it).
std::optional<Detection> NoisyTrueDetection(GroundTruthInstance& g, Rng& rng,
                                            const OracleOptions& o, int width, int height,
                                            const std::vector<std::string>& object_labels,
                                            const std::vector<std::string>& element_labels) {
  // Fixed number of draws per stage, so each noise knob leaves the others' draws unchanged.
  const double u_miss = rng.Uniform();
  const double u_confuse = rng.Uniform();
  const uint64_t pick = rng.NextU64();
  const double jx0 = rng.Normal(), jy0 = rng.Normal(), jx1 = rng.Normal(), jy1 = rng.Normal();
  const double morph = rng.Normal();
  const double u_score = rng.Uniform();
  if (u_miss < o.miss_rate) return std::nullopt;

  Detection d;
  d.kind = g.kind;
  d.label = g.label;
  d.affordance = g.affordance;
  const auto& vocab = g.kind == DetectionKind::kObject ? object_labels : element_labels;
  if (u_confuse < o.label_confusion && vocab.size() > 1) {
    std::vector<std::string> others;
    for (const auto& l : vocab)
      if (l != g.label) others.push_back(l);
    d.label = others[pick % others.size()];
    if (g.kind == DetectionKind::kElement) d.affordance = FindAffordance(d.label);
  }
  const double bw = g.box_px.width(), bh = g.box_px.height();
  d.box_px = ClipToImage(
      {g.box_px.x_min + jx0 * o.box_jitter * bw, g.box_px.y_min + jy0 * o.box_jitter * bh,
       g.box_px.x_max + jx1 * o.box_jitter * bw, g.box_px.y_max + jy1 * o.box_jitter * bh},
      width, height);
  if (d.box_px.empty()) return std::nullopt;
  d.score = o.score_min + (o.score_max - o.score_min) * u_score;

  if (o.masks && !g.mask.empty()) {
    const int radius =
        o.mask_dilate_px + static_cast<int>(std::lround(morph * o.mask_morph_sigma_px));
    // Without a radius the truth's mask is taken as it is; a morphology writes a new one.
    cv::Mat morphed;
    cv::Rect bounds;  // of the nonzero pixels of `morphed`, when known (then some exist)
    if (radius > 0) {
      cv::dilate(g.mask, morphed, Disk(radius));
    } else if (radius < 0) {
      cv::erode(g.mask, morphed, Disk(-radius));
    } else {
      morphed = std::move(g.mask);
      bounds = g.mask_bounds;
    }
    g.mask.release();  // one full-frame mask per instance at a time bounds a frame's memory
    // A box-prompted segmenter answers inside its box.
    const auto [c0, c1] = PixelRange(d.box_px.x_min, d.box_px.x_max, width);
    const auto [r0, r1] = PixelRange(d.box_px.y_min, d.box_px.y_max, height);
    if (c1 <= c0 || r1 <= r0) return std::nullopt;  // nothing left: the detector missed it
    const cv::Rect roi(c0, r0, c1 - c0, r1 - r0);
    d.mask = MaskInsideBox(std::move(morphed), roi, bounds, width, height);
    if (!KnownInside(bounds, roi) &&
        cv::countNonZero(d.mask(bounds.empty() ? roi : (roi & bounds))) == 0)
      return std::nullopt;
  }
  d.feature = NoisyFeature(g.label, o, rng);  // what a CLIP crop sees: the true class
  return d;
}

// False positive number `j` of a frame: a random box of a random class of `vocab`, with an
// ellipse mask when masks are on; nothing when its box holds no pixel.
std::optional<Detection> FalsePositive(
    uint64_t fp_seed, int j, const std::vector<std::pair<DetectionKind, const std::string*>>& vocab,
    const OracleOptions& o, int width, int height) {
  Rng rng(fp_seed, 1 + static_cast<uint64_t>(j));
  const auto& [kind, label] = vocab[rng.Index(vocab.size())];
  const double lo = std::min(o.fp_min_size_ratio, o.fp_max_size_ratio);
  const double hi = std::max(o.fp_min_size_ratio, o.fp_max_size_ratio);
  const double bw = std::max(1.0, rng.Uniform(lo, hi) * width);
  const double bh = std::max(1.0, rng.Uniform(lo, hi) * height);
  const double x0 = rng.Uniform(-0.5, std::max(-0.5, width - 0.5 - bw));
  const double y0 = rng.Uniform(-0.5, std::max(-0.5, height - 0.5 - bh));
  Detection d;
  d.kind = kind;
  d.label = *label;
  if (kind == DetectionKind::kElement) d.affordance = FindAffordance(*label);
  d.box_px = ClipToImage({x0, y0, x0 + bw, y0 + bh}, width, height);
  d.score = rng.Uniform(std::min(o.fp_score_min, o.fp_score_max),
                        std::max(o.fp_score_min, o.fp_score_max));
  if (o.masks) {
    d.mask = cv::Mat::zeros(height, width, CV_8UC1);
    const cv::Point centre(PixelIndex(0.5 * (d.box_px.x_min + d.box_px.x_max)),
                           PixelIndex(0.5 * (d.box_px.y_min + d.box_px.y_max)));
    cv::ellipse(d.mask, centre,
                cv::Size(std::max(0, static_cast<int>(0.5 * d.box_px.width()) - 1),
                         std::max(0, static_cast<int>(0.5 * d.box_px.height()) - 1)),
                0, 0, 360, cv::Scalar(255), cv::FILLED);
    if (cv::countNonZero(d.mask) == 0) {  // a box a few pixels wide: take its pixels
      const auto [c0, c1] = PixelRange(d.box_px.x_min, d.box_px.x_max, width);
      const auto [r0, r1] = PixelRange(d.box_px.y_min, d.box_px.y_max, height);
      if (c1 <= c0 || r1 <= r0) return std::nullopt;
      d.mask(cv::Rect(c0, r0, c1 - c0, r1 - r0)).setTo(255);
    }
  }
  d.feature = NoisyFeature(*label, o, rng);
  return d;
}

}  // namespace

FrameDetections ApplyOracleNoise(std::vector<GroundTruthInstance> truth,
                                 const std::string& frame_id, int width, int height,
                                 size_t frame_idx, const OracleOptions& o,
                                 const std::vector<std::string>& object_labels,
                                 const std::vector<std::string>& element_labels) {
  FrameDetections out;
  out.frame_id = frame_id;
  out.image_width = width;
  out.image_height = height;
  Rng frame_rng(o.seed, frame_idx);
  const uint64_t instance_seed = frame_rng.NextU64();
  const uint64_t fp_seed = frame_rng.NextU64();
  for (size_t i = 0; i < truth.size(); ++i) {
    Rng rng(instance_seed, i);
    if (auto d = NoisyTrueDetection(truth[i], rng, o, width, height, object_labels, element_labels))
      out.detections.push_back(std::move(*d));
  }
  Rng fp_rng(fp_seed, 0);
  std::vector<std::pair<DetectionKind, const std::string*>> vocab;
  if (o.objects)
    for (const auto& l : object_labels) vocab.emplace_back(DetectionKind::kObject, &l);
  if (o.elements)
    for (const auto& l : element_labels) vocab.emplace_back(DetectionKind::kElement, &l);
  const double whole = std::floor(o.false_positives_per_frame);
  const int count =
      static_cast<int>(whole) + (fp_rng.Uniform() < o.false_positives_per_frame - whole ? 1 : 0);
  for (int j = 0; j < count && !vocab.empty(); ++j)
    if (auto d = FalsePositive(fp_seed, j, vocab, o, width, height))
      out.detections.push_back(std::move(*d));
  return out;
}

OracleDetector::OracleDetector(OracleGroundTruth gt, OracleOptions options,
                               dataset::ProjectionOptions projection)
    : gt_(std::move(gt)),
      blocks_(OracleBlocks(gt_)),
      options_(std::move(options)),
      projection_(projection) {
  OracleOptions::Table().Validate(options_, "oracle options");
  std::set<std::string> objects, elements;
  for (const auto& o : gt_.scan_objects) objects.insert(o.label);
  for (const auto& o : gt_.box_objects) objects.insert(o.label);
  for (const auto& a : gt_.annotations.annotations)
    if (a.label && *a.label != Affordance::kExclude)
      elements.insert(std::string(AffordanceName(*a.label)));
  object_labels_.assign(objects.begin(), objects.end());
  element_labels_.assign(elements.begin(), elements.end());
}

FrameDetections OracleDetector::Detect(const Frame& frame, size_t frame_idx) const {
  cv::Mat instance_ids;
  if (gt_.has_instance_images)
    instance_ids = ReadInstanceImage(
        io::SyntheticInstancePath(gt_.visit_dir, gt_.video_id, frame.info.frame_id));
  dataset::LogMinBoxAreaOnce(projection_, frame.info.intrinsics.width, frame.info.intrinsics.height,
                             "oracle");
  auto truth = GroundTruthInFrame(gt_, blocks_, frame.info, frame.depth_m, instance_ids,
                                  projection_, options_);
  instance_ids.release();
  return ApplyOracleNoise(std::move(truth), frame.info.frame_id, frame.info.intrinsics.width,
                          frame.info.intrinsics.height, frame_idx, options_, object_labels_,
                          element_labels_);
}

}  // namespace fungraph::detect
