#pragma once
// Box-prompted segmentation without weights: the stand-in for SAM2 when a detection has a box but
// no mask (the OpenCV DNN detector, box-only detection files). From the depth inside the box:
//   1. a centre-weighted histogram of the valid depths (bins of histogram_bin_m; each pixel's
//      weight falls off as a Gaussian of its distance from the box centre, sigma =
//      centre_sigma_ratio x the box half-size), smoothed over 3 bins;
//   2. the foreground depth = the NEAREST local maximum holding at least min_mode_fraction of the
//      weight (robust to a few flying pixels in front; the object is what the box is centred on
//      and what is in front of the background);
//   3. region growing from the pixels within one bin of that depth, over 4-neighbours inside the
//      box whose depth changes by at most max_step_m + max_step_ratio x depth per pixel (follows a
//      slanted surface, stops at depth discontinuities) and stays within depth_band_m of the
//      foreground depth (does not leak along a floor).
// The result is a CV_8UC1 full-image mask (255 inside), empty Mat when the box holds no valid
// depth. Pure and thread-safe.

#include <opencv2/core/mat.hpp>

#include "fungraph/core/detection.h"
#include "fungraph/core/options.h"
#include "fungraph/core/scene_types.h"

namespace fungraph::detect {

struct BoxSegmenterOptions {
  double histogram_bin_m = 0.02;
  double centre_sigma_ratio = 0.5;
  double min_mode_fraction = 0.1;
  double depth_band_m = 0.5;
  double max_step_m = 0.02;
  double max_step_ratio = 0.01;

  static const OptionTable<BoxSegmenterOptions>& Table();  // group "box_segmenter"
};

// `depth_m` is CV_32FC1 metres (0 / NaN = invalid), of the image size or scaled to it;
// `box_px` in image pixels (centres at integers), image `width` x `height`.
cv::Mat SegmentBoxFromDepth(const cv::Mat& depth_m, const Box2d& box_px, int width, int height,
                            const BoxSegmenterOptions& options);

// Intersection over union of two CV_8UC1 masks of the same size (0 when both are empty).
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace fungraph::detect
