#pragma once
// The oracle detector as it was before the speed work of issue 15 (fungraph 9cda081), kept only
// for bench_oracle: the baseline of "oracle ms/frame, old vs new" in the same run, and a check
// that the new path gives the same detections. Not part of the library; do not use elsewhere.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "fungraph/core/camera.h"
#include "fungraph/core/error.h"
#include "fungraph/core/random.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/io/synthetic_gt.h"

namespace fungraph::detect::reference {

namespace {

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
Box2d MaskBox(const cv::Mat& mask) {
  const cv::Rect r = cv::boundingRect(mask);
  if (r.area() == 0) return {};
  return {r.x - 0.5, r.y - 0.5, r.x + r.width - 0.5, r.y + r.height - 0.5};
}

Box2d ClipToImage(const Box2d& b, int width, int height) {
  return {std::clamp(b.x_min, -0.5, width - 0.5), std::clamp(b.y_min, -0.5, height - 0.5),
          std::clamp(b.x_max, -0.5, width - 0.5), std::clamp(b.y_max, -0.5, height - 0.5)};
}

// Pixel index range [lo, hi) whose centres lie in [a, b).
std::pair<int, int> PixelRange(double a, double b, int n) {
  return {std::clamp(static_cast<int>(std::ceil(a)), 0, n),
          std::clamp(static_cast<int>(std::ceil(b)), 0, n)};
}

cv::Mat InstanceMask(const cv::Mat& instance_ids, uint16_t id) {
  if (instance_ids.empty() || id == 0) return {};
  cv::Mat mask = (instance_ids == id);
  return cv::countNonZero(mask) > 0 ? mask : cv::Mat();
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

inline std::vector<GroundTruthInstance> GroundTruthInFrame(
    const OracleGroundTruth& gt, const FrameInfo& info, const cv::Mat& depth_m,
    const cv::Mat& instance_ids, const dataset::ProjectionOptions& projection,
    const OracleOptions& options) {
  const int w = info.intrinsics.width, h = info.intrinsics.height;
  if (!instance_ids.empty() &&
      (instance_ids.cols != w || instance_ids.rows != h || instance_ids.type() != CV_16UC1))
    ThrowBadInput(
        gt.source,
        "instance-id image of frame " + info.frame_id + " must be uint16 of the frame size",
        std::to_string(instance_ids.cols) + "x" + std::to_string(instance_ids.rows),
        "expected " + std::to_string(w) + "x" + std::to_string(h));
  std::vector<GroundTruthInstance> out;

  if (options.objects) {
    const double min_area_px2 =
        gt.scan_objects.empty() ? 0.0 : dataset::MinBoxAreaPx2(projection, w, h);
    for (const auto& obj : gt.scan_objects) {
      const auto p = dataset::ProjectPointSet(gt.scan_points_world, obj.scan_indices, info, depth_m,
                                              projection, /*want_pixels=*/true);
      if (p.num_visible == 0 || p.box_px.area() < min_area_px2 ||
          p.visible_fraction < options.object_min_visible_fraction)
        continue;
      GroundTruthInstance g{DetectionKind::kObject, obj.label, std::nullopt, p.box_px, {}, {}};
      g.mask = InstanceMask(instance_ids, obj.instance_id);
      for (uint16_t part : obj.part_instance_ids) {
        const cv::Mat part_mask = InstanceMask(instance_ids, part);
        if (part_mask.empty()) continue;
        if (g.mask.empty())
          g.mask = part_mask;
        else
          g.mask |= part_mask;
      }
      if (g.mask.empty())
        g.mask = DensifiedMask(p.visible_pixels, info, depth_m, options.point_spacing_m);
      else
        g.box_px = MaskBox(g.mask);
      out.push_back(std::move(g));
    }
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
      // Mask: pixels whose depth back-projects inside the 3D box (the visible surface of it).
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

  if (options.elements) {
    const auto projected = dataset::ProjectAnnotations(gt.scan_points_world, gt.annotations, info,
                                                       depth_m, projection, /*want_pixels=*/true);
    for (const auto& p : projected) {
      if (!p.kept || !p.has_label || p.label == Affordance::kExclude) continue;
      GroundTruthInstance g{
          DetectionKind::kElement, std::string(AffordanceName(p.label)), p.label, p.box_px, {}, {}};
      const uint16_t id = p.annotation_idx < gt.element_instance_ids.size()
                              ? gt.element_instance_ids[p.annotation_idx]
                              : 0;
      g.mask = InstanceMask(instance_ids, id);
      if (g.mask.empty())
        g.mask = DensifiedMask(p.visible_pixels, info, depth_m, options.point_spacing_m);
      else
        g.box_px = MaskBox(g.mask);
      out.push_back(std::move(g));
    }
  }
  return out;
}

inline FrameDetections ApplyOracleNoise(const std::vector<GroundTruthInstance>& truth,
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
    const GroundTruthInstance& g = truth[i];
    Rng rng(instance_seed, i);
    // Fixed number of draws per stage, so each noise knob leaves the others' draws unchanged.
    const double u_miss = rng.Uniform();
    const double u_confuse = rng.Uniform();
    const uint64_t pick = rng.NextU64();
    const double jx0 = rng.Normal(), jy0 = rng.Normal(), jx1 = rng.Normal(), jy1 = rng.Normal();
    const double morph = rng.Normal();
    const double u_score = rng.Uniform();
    if (u_miss < o.miss_rate) continue;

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
    if (d.box_px.empty()) continue;
    d.score = o.score_min + (o.score_max - o.score_min) * u_score;

    if (o.masks && !g.mask.empty()) {
      const int radius =
          o.mask_dilate_px + static_cast<int>(std::lround(morph * o.mask_morph_sigma_px));
      if (radius > 0)
        cv::dilate(g.mask, d.mask, Disk(radius));
      else if (radius < 0)
        cv::erode(g.mask, d.mask, Disk(-radius));
      else
        d.mask = g.mask.clone();
      // A box-prompted segmenter answers inside its box.
      const auto [c0, c1] = PixelRange(d.box_px.x_min, d.box_px.x_max, width);
      const auto [r0, r1] = PixelRange(d.box_px.y_min, d.box_px.y_max, height);
      cv::Mat clipped = cv::Mat::zeros(height, width, CV_8UC1);
      if (c1 > c0 && r1 > r0) {
        const cv::Rect roi(c0, r0, c1 - c0, r1 - r0);
        d.mask(roi).copyTo(clipped(roi));
      }
      d.mask = clipped;
      if (cv::countNonZero(d.mask) == 0) continue;  // nothing left: the detector missed it
    }
    d.feature = NoisyFeature(g.label, o, rng);  // what a CLIP crop sees: the true class
    out.detections.push_back(std::move(d));
  }

  // False positives.
  Rng fp_rng(fp_seed, 0);
  std::vector<std::pair<DetectionKind, const std::string*>> vocab;
  if (o.objects)
    for (const auto& l : object_labels) vocab.emplace_back(DetectionKind::kObject, &l);
  if (o.elements)
    for (const auto& l : element_labels) vocab.emplace_back(DetectionKind::kElement, &l);
  const double whole = std::floor(o.false_positives_per_frame);
  const int count =
      static_cast<int>(whole) + (fp_rng.Uniform() < o.false_positives_per_frame - whole ? 1 : 0);
  for (int j = 0; j < count && !vocab.empty(); ++j) {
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
        if (c1 <= c0 || r1 <= r0) continue;
        d.mask(cv::Rect(c0, r0, c1 - c0, r1 - r0)).setTo(255);
      }
    }
    d.feature = NoisyFeature(*label, o, rng);
    out.detections.push_back(std::move(d));
  }
  return out;
}

// OracleDetector::Detect of that version.
inline FrameDetections Detect(const OracleGroundTruth& gt, const OracleOptions& options,
                              const dataset::ProjectionOptions& projection,
                              const std::vector<std::string>& object_labels,
                              const std::vector<std::string>& element_labels, const Frame& frame,
                              size_t frame_idx) {
  cv::Mat instance_ids;
  if (gt.has_instance_images)
    instance_ids = ReadInstanceImage(
        io::SyntheticInstancePath(gt.visit_dir, gt.video_id, frame.info.frame_id));
  const auto truth = reference::GroundTruthInFrame(gt, frame.info, frame.depth_m, instance_ids,
                                                   projection, options);
  return reference::ApplyOracleNoise(truth, frame.info.frame_id, frame.info.intrinsics.width,
                                     frame.info.intrinsics.height, frame_idx, options,
                                     object_labels, element_labels);
}

}  // namespace fungraph::detect::reference
