#include "fungraph/detect/box_segmenter.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "fungraph/core/camera.h"
#include "fungraph/core/error.h"

namespace fungraph::detect {

const OptionTable<BoxSegmenterOptions>& BoxSegmenterOptions::Table() {
  using O = BoxSegmenterOptions;
  static const OptionTable<O> t(
      "box_segmenter",
      {Opt("histogram_bin_m", &O::histogram_bin_m, "m", "depth histogram bin width",
           AllOf({GreaterThan(0.0), InRange(0.0, 1.0)})),
       Opt("centre_sigma_ratio", &O::centre_sigma_ratio, "",
           "pixel weight sigma as a fraction of the box half-size",
           AllOf({GreaterThan(0.0), InRange(0.0, 100.0)})),
       Opt("min_mode_fraction", &O::min_mode_fraction, "",
           "min weight fraction of the foreground depth mode", InRange(0.0, 1.0)),
       Opt("depth_band_m", &O::depth_band_m, "m",
           "max distance of a mask pixel's depth from the foreground depth",
           AllOf({GreaterThan(0.0), InRange(0.0, 10.0)})),
       Opt("max_step_m", &O::max_step_m, "m", "max depth change between neighbouring pixels",
           InRange(0.0, 10.0)),
       Opt("max_step_ratio", &O::max_step_ratio, "",
           "extra allowed depth change per metre of depth", InRange(0.0, 10.0))});
  return t;
}

cv::Mat SegmentBoxFromDepth(const cv::Mat& depth_m, const Box2d& box_px, int width, int height,
                            const BoxSegmenterOptions& o) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1)
    ThrowBadInput("", "box segmentation needs a CV_32FC1 depth image",
                  "type " + std::to_string(depth_m.type()));
  // Pixels whose centres lie in the box: [ceil(x_min), ceil(x_max)).
  const int c0 = std::clamp(static_cast<int>(std::ceil(box_px.x_min)), 0, width);
  const int c1 = std::clamp(static_cast<int>(std::ceil(box_px.x_max)), 0, width);
  const int r0 = std::clamp(static_cast<int>(std::ceil(box_px.y_min)), 0, height);
  const int r1 = std::clamp(static_cast<int>(std::ceil(box_px.y_max)), 0, height);
  const int bw = c1 - c0, bh = r1 - r0;
  if (bw <= 0 || bh <= 0) return {};

  // Depth of the box's pixels at image resolution (nearest sample when sizes differ).
  const bool same = depth_m.cols == width && depth_m.rows == height;
  const double sx = static_cast<double>(depth_m.cols) / width;
  const double sy = static_cast<double>(depth_m.rows) / height;
  std::vector<float> z(static_cast<size_t>(bw) * bh, 0.f);
  float z_min = INFINITY, z_max = 0;
  for (int r = 0; r < bh; ++r)
    for (int c = 0; c < bw; ++c) {
      float d;
      if (same)
        d = depth_m.ptr<float>(r0 + r)[c0 + c];
      else {
        const int dc = std::clamp(PixelIndex((c0 + c + 0.5) * sx - 0.5), 0, depth_m.cols - 1);
        const int dr = std::clamp(PixelIndex((r0 + r + 0.5) * sy - 0.5), 0, depth_m.rows - 1);
        d = depth_m.ptr<float>(dr)[dc];
      }
      if (!(d > 0) || !std::isfinite(d)) continue;
      z[static_cast<size_t>(r) * bw + c] = d;
      z_min = std::min(z_min, d);
      z_max = std::max(z_max, d);
    }
  if (!(z_max > 0)) return {};

  // 1. Centre-weighted depth histogram.
  const int bins = std::max(1, static_cast<int>((z_max - z_min) / o.histogram_bin_m) + 1);
  std::vector<double> hist(bins, 0.0);
  const double cx = 0.5 * (bw - 1), cy = 0.5 * (bh - 1);
  const double sig_x = std::max(1.0, o.centre_sigma_ratio * 0.5 * bw);
  const double sig_y = std::max(1.0, o.centre_sigma_ratio * 0.5 * bh);
  double total = 0;
  for (int r = 0; r < bh; ++r)
    for (int c = 0; c < bw; ++c) {
      const float d = z[static_cast<size_t>(r) * bw + c];
      if (d <= 0) continue;
      const double dx = (c - cx) / sig_x, dy = (r - cy) / sig_y;
      const double w = std::exp(-0.5 * (dx * dx + dy * dy));
      hist[std::min(bins - 1, static_cast<int>((d - z_min) / o.histogram_bin_m))] += w;
      total += w;
    }
  std::vector<double> smooth(bins);
  for (int b = 0; b < bins; ++b)
    smooth[b] = hist[b] + (b > 0 ? hist[b - 1] : 0) + (b + 1 < bins ? hist[b + 1] : 0);
  // 2. Nearest local maximum with enough weight (the global maximum if none qualifies).
  int mode = static_cast<int>(std::max_element(smooth.begin(), smooth.end()) - smooth.begin());
  for (int b = 0; b < bins; ++b) {
    const bool local_max =
        (b == 0 || smooth[b] >= smooth[b - 1]) && (b + 1 == bins || smooth[b] >= smooth[b + 1]);
    if (local_max && smooth[b] >= o.min_mode_fraction * total) {
      mode = b;
      break;
    }
  }
  const double z_fg = z_min + (mode + 0.5) * o.histogram_bin_m;

  // 3. Region growing from the pixels at the foreground depth.
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8UC1);
  std::vector<uint8_t> in(static_cast<size_t>(bw) * bh, 0);
  std::vector<int> queue;
  for (int i = 0; i < bw * bh; ++i)
    if (z[i] > 0 && std::abs(z[i] - z_fg) <= o.histogram_bin_m) {
      in[i] = 1;
      queue.push_back(i);
    }
  for (size_t q = 0; q < queue.size(); ++q) {
    const int i = queue[q], r = i / bw, c = i % bw;
    const float d = z[i];
    const double step = o.max_step_m + o.max_step_ratio * d;
    const int nbr[4][2] = {{r - 1, c}, {r + 1, c}, {r, c - 1}, {r, c + 1}};
    for (const auto& n : nbr) {
      if (n[0] < 0 || n[0] >= bh || n[1] < 0 || n[1] >= bw) continue;
      const int j = n[0] * bw + n[1];
      if (in[j] || z[j] <= 0) continue;
      if (std::abs(z[j] - d) > step || std::abs(z[j] - z_fg) > o.depth_band_m) continue;
      in[j] = 1;
      queue.push_back(j);
    }
  }
  for (int i = 0; i < bw * bh; ++i)
    if (in[i]) mask.ptr<uint8_t>(r0 + i / bw)[c0 + i % bw] = 255;
  return mask;
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() && b.empty()) return 0.0;
  if (a.empty() || b.empty()) return 0.0;
  CV_Assert(a.size() == b.size() && a.type() == CV_8UC1 && b.type() == CV_8UC1);
  size_t inter = 0, uni = 0;
  for (int r = 0; r < a.rows; ++r) {
    const uint8_t* pa = a.ptr<uint8_t>(r);
    const uint8_t* pb = b.ptr<uint8_t>(r);
    for (int c = 0; c < a.cols; ++c) {
      inter += (pa[c] && pb[c]);
      uni += (pa[c] || pb[c]);
    }
  }
  return uni ? static_cast<double>(inter) / uni : 0.0;
}

}  // namespace fungraph::detect
