#include "fungraph/detect/box_segmenter.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

namespace fungraph::detect {
namespace {

// 40x30 image, background wall at 3 m, an object at 1.5 m on cols 10..19, rows 8..17.
cv::Mat WallAndObject() {
  cv::Mat depth(30, 40, CV_32FC1, cv::Scalar(3.0f));
  depth(cv::Rect(10, 8, 10, 10)).setTo(1.5f);
  return depth;
}

cv::Mat Rect(int w, int h, const cv::Rect& r) {
  cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
  m(r).setTo(255);
  return m;
}

TEST(BoxSegmenter, ForegroundObjectInFrontOfAWall) {
  const cv::Mat depth = WallAndObject();
  // A loose box: 3 px of wall on every side of the object.
  const cv::Mat mask = SegmentBoxFromDepth(depth, {6.5, 4.5, 22.5, 20.5}, 40, 30, {});
  ASSERT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(MaskIoU(mask, Rect(40, 30, {10, 8, 10, 10})), 1.0);
}

TEST(BoxSegmenter, IgnoresAFewFlyingPixelsInFront) {
  cv::Mat depth = WallAndObject();
  depth.at<float>(9, 11) = 0.4f;
  depth.at<float>(15, 18) = 0.5f;
  const cv::Mat mask = SegmentBoxFromDepth(depth, {6.5, 4.5, 22.5, 20.5}, 40, 30, {});
  EXPECT_EQ(cv::countNonZero(mask), 98);
  EXPECT_EQ(mask.at<uint8_t>(9, 11), 0);
  EXPECT_EQ(mask.at<uint8_t>(10, 11), 255);
}

TEST(BoxSegmenter, FollowsASlantedSurface) {
  // A surface whose depth grows 1 cm per column from 1.0 m (cols 5..34, rows 5..24), wall at 3 m.
  cv::Mat depth(30, 40, CV_32FC1, cv::Scalar(3.0f));
  for (int r = 5; r < 25; ++r)
    for (int c = 5; c < 35; ++c) depth.at<float>(r, c) = 1.0f + 0.01f * (c - 5);
  const cv::Mat mask = SegmentBoxFromDepth(depth, {2.5, 2.5, 37.5, 27.5}, 40, 30, {});
  EXPECT_EQ(MaskIoU(mask, Rect(40, 30, {5, 5, 30, 20})), 1.0);
}

TEST(BoxSegmenter, NoValidDepthGivesNoMaskAndSizesAreScaled) {
  const cv::Mat none = cv::Mat::zeros(30, 40, CV_32FC1);
  EXPECT_TRUE(SegmentBoxFromDepth(none, {6.5, 4.5, 22.5, 20.5}, 40, 30, {}).empty());
  cv::Mat nan(30, 40, CV_32FC1, cv::Scalar(std::nanf("")));
  EXPECT_TRUE(SegmentBoxFromDepth(nan, {6.5, 4.5, 22.5, 20.5}, 40, 30, {}).empty());
  // Depth at half the image resolution: the mask is at image resolution.
  cv::Mat half(15, 20, CV_32FC1, cv::Scalar(3.0f));
  half(cv::Rect(5, 4, 5, 5)).setTo(1.5f);  // image cols 10..19, rows 8..17
  const cv::Mat mask = SegmentBoxFromDepth(half, {6.5, 4.5, 22.5, 20.5}, 40, 30, {});
  ASSERT_EQ(mask.size(), cv::Size(40, 30));
  EXPECT_EQ(MaskIoU(mask, Rect(40, 30, {10, 8, 10, 10})), 1.0);
}

TEST(MaskIoU, ByHand) {
  const cv::Mat a = Rect(10, 10, {0, 0, 4, 4}), b = Rect(10, 10, {2, 0, 4, 4});
  EXPECT_DOUBLE_EQ(MaskIoU(a, b), 8.0 / 24.0);
  EXPECT_DOUBLE_EQ(MaskIoU(a, cv::Mat()), 0.0);
}

}  // namespace
}  // namespace fungraph::detect
