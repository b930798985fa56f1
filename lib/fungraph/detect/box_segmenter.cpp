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

namespace {

// The pixels whose centres lie in a box: columns [c0, c0 + w), rows [r0, r0 + h), clipped to the
// image; pixel c covers [c - 0.5, c + 0.5), so the first centre in [x_min, x_max) is ceil(x_min).
struct BoxPixels {
  int c0 = 0, r0 = 0, w = 0, h = 0;
};

BoxPixels PixelsInBox(const Box2d& box_px, int width, int height) {
  const int c0 = std::clamp(static_cast<int>(std::ceil(box_px.x_min)), 0, width);
  const int c1 = std::clamp(static_cast<int>(std::ceil(box_px.x_max)), 0, width);
  const int r0 = std::clamp(static_cast<int>(std::ceil(box_px.y_min)), 0, height);
  const int r1 = std::clamp(static_cast<int>(std::ceil(box_px.y_max)), 0, height);
  return {c0, r0, c1 - c0, r1 - r0};
}

// The box's depths, row-major (0 where invalid), with the range of the valid ones.
struct BoxDepths {
  std::vector<float> z;
  float z_min = INFINITY, z_max = 0;
};

// Depth of the box's pixels at image resolution (nearest sample when the depth image's size
// differs from the image's); 0, NaN and infinite depths are invalid and stay 0.
BoxDepths SampleBoxDepths(const cv::Mat& depth_m, const BoxPixels& box, int width, int height) {
  const bool same = depth_m.cols == width && depth_m.rows == height;
  const double sx = static_cast<double>(depth_m.cols) / width;
  const double sy = static_cast<double>(depth_m.rows) / height;
  BoxDepths out;
  out.z.assign(static_cast<size_t>(box.w) * box.h, 0.f);
  for (int r = 0; r < box.h; ++r)
    for (int c = 0; c < box.w; ++c) {
      float d;
      if (same)
        d = depth_m.ptr<float>(box.r0 + r)[box.c0 + c];
      else {
        const int dc = std::clamp(PixelIndex((box.c0 + c + 0.5) * sx - 0.5), 0, depth_m.cols - 1);
        const int dr = std::clamp(PixelIndex((box.r0 + r + 0.5) * sy - 0.5), 0, depth_m.rows - 1);
        d = depth_m.ptr<float>(dr)[dc];
      }
      if (!(d > 0) || !std::isfinite(d)) continue;
      out.z[static_cast<size_t>(r) * box.w + c] = d;
      out.z_min = std::min(out.z_min, d);
      out.z_max = std::max(out.z_max, d);
    }
  return out;
}

struct DepthHistogram {
  std::vector<double> weight;  // per bin of histogram_bin_m from z_min
  double total = 0;
};

// Step 1: the depth histogram, each pixel weighted by a Gaussian of its distance from the box
// centre (the object is what the box is centred on).
DepthHistogram CentreWeightedHistogram(const BoxDepths& depths, const BoxPixels& box,
                                       const BoxSegmenterOptions& o) {
  const int bins =
      std::max(1, static_cast<int>((depths.z_max - depths.z_min) / o.histogram_bin_m) + 1);
  DepthHistogram hist;
  hist.weight.assign(bins, 0.0);
  const double cx = 0.5 * (box.w - 1), cy = 0.5 * (box.h - 1);
  const double sig_x = std::max(1.0, o.centre_sigma_ratio * 0.5 * box.w);
  const double sig_y = std::max(1.0, o.centre_sigma_ratio * 0.5 * box.h);
  for (int r = 0; r < box.h; ++r)
    for (int c = 0; c < box.w; ++c) {
      const float d = depths.z[static_cast<size_t>(r) * box.w + c];
      if (d <= 0) continue;
      const double dx = (c - cx) / sig_x, dy = (r - cy) / sig_y;
      const double w = std::exp(-0.5 * (dx * dx + dy * dy));
      const int bin = std::min(bins - 1, static_cast<int>((d - depths.z_min) / o.histogram_bin_m));
      hist.weight[bin] += w;
      hist.total += w;
    }
  return hist;
}

// Each bin plus its two neighbours.
std::vector<double> SmoothOverThreeBins(const std::vector<double>& hist) {
  const int bins = static_cast<int>(hist.size());
  std::vector<double> smooth(bins);
  for (int b = 0; b < bins; ++b)
    smooth[b] = hist[b] + (b > 0 ? hist[b - 1] : 0) + (b + 1 < bins ? hist[b + 1] : 0);
  return smooth;
}

// Step 2: the foreground depth, at the nearest local maximum of the smoothed histogram with
// enough weight (robust to a few flying pixels in front), else at the global maximum.
double ForegroundDepth(const BoxDepths& depths, const DepthHistogram& hist,
                       const BoxSegmenterOptions& o) {
  const std::vector<double> smooth = SmoothOverThreeBins(hist.weight);
  const int bins = static_cast<int>(smooth.size());
  int mode = static_cast<int>(std::max_element(smooth.begin(), smooth.end()) - smooth.begin());
  for (int b = 0; b < bins; ++b) {
    const bool local_max =
        (b == 0 || smooth[b] >= smooth[b - 1]) && (b + 1 == bins || smooth[b] >= smooth[b + 1]);
    if (local_max && smooth[b] >= o.min_mode_fraction * hist.total) {
      mode = b;
      break;
    }
  }
  return depths.z_min + (mode + 0.5) * o.histogram_bin_m;
}

// Step 3: the box pixels reached by region growing from those within one bin of the foreground
// depth, over 4-neighbours whose depth steps by little (follows a slanted surface, stops at
// depth discontinuities) and stays near the foreground depth (does not leak along a floor).
std::vector<uint8_t> GrowForeground(const BoxDepths& depths, const BoxPixels& box, double z_fg,
                                    const BoxSegmenterOptions& o) {
  const std::vector<float>& z = depths.z;
  const int bw = box.w, bh = box.h;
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
  return in;
}

// The full-image mask (255 inside) of the box pixels marked in `in`.
cv::Mat ImageMask(const std::vector<uint8_t>& in, const BoxPixels& box, int width, int height) {
  cv::Mat mask = cv::Mat::zeros(height, width, CV_8UC1);
  for (int i = 0; i < box.w * box.h; ++i)
    if (in[i]) mask.ptr<uint8_t>(box.r0 + i / box.w)[box.c0 + i % box.w] = 255;
  return mask;
}

}  // namespace

cv::Mat SegmentBoxFromDepth(const cv::Mat& depth_m, const Box2d& box_px, int width, int height,
                            const BoxSegmenterOptions& o) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1)
    ThrowBadInput("", "box segmentation needs a CV_32FC1 depth image",
                  "type " + std::to_string(depth_m.type()));
  const BoxPixels box = PixelsInBox(box_px, width, height);
  if (box.w <= 0 || box.h <= 0) return {};
  const BoxDepths depths = SampleBoxDepths(depth_m, box, width, height);
  if (!(depths.z_max > 0)) return {};
  const DepthHistogram hist = CentreWeightedHistogram(depths, box, o);
  const double z_fg = ForegroundDepth(depths, hist, o);
  return ImageMask(GrowForeground(depths, box, z_fg, o), box, width, height);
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
