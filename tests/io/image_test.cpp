#include "fungraph/io/image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;

TEST(DepthPng, MillimetresBecomeMetresAndInvalidMarkersZero) {
  fungraph::testing::TempDir dir;
  cv::Mat raw(2, 3, CV_16UC1);
  raw.at<uint16_t>(0, 0) = 0;
  raw.at<uint16_t>(0, 1) = 1234;
  raw.at<uint16_t>(0, 2) = 65535;
  raw.at<uint16_t>(1, 0) = 801;
  raw.at<uint16_t>(1, 1) = 65534;
  raw.at<uint16_t>(1, 2) = 1;
  ASSERT_TRUE(cv::imwrite((dir / "d.png").string(), raw));
  const cv::Mat d = ReadDepthPng(dir / "d.png");
  ASSERT_EQ(d.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 0.f);
  EXPECT_FLOAT_EQ(d.at<float>(0, 1), 1.234f);
  EXPECT_FLOAT_EQ(d.at<float>(0, 2), 0.f);  // 65535 = invalid (7-Scenes)
  EXPECT_FLOAT_EQ(d.at<float>(1, 0), 0.801f);
  EXPECT_FLOAT_EQ(d.at<float>(1, 1), 65.534f);
  EXPECT_FLOAT_EQ(d.at<float>(1, 2), 0.001f);
  DepthReadOptions tum;
  tum.metres_per_unit = 1.0 / 5000;
  tum.invalid_65535 = false;
  EXPECT_FLOAT_EQ(ReadDepthPng(dir / "d.png", tum).at<float>(0, 2), 65535.f / 5000);
}

// Every uint16 value, in rows whose width is no multiple of the 8 samples converted at a time:
// each float must be the scalar product v * scale, or 0 for the invalid markers.
TEST(DepthPng, EveryValueConvertsAsTheScalarProduct) {
  fungraph::testing::TempDir dir;
  cv::Mat raw(4096, 17, CV_16UC1, cv::Scalar(0));  // 69632 samples >= 65536 values
  for (int i = 0; i < raw.rows * raw.cols; ++i)
    raw.at<uint16_t>(i / raw.cols, i % raw.cols) = static_cast<uint16_t>((i * 40503) & 0xFFFF);
  ASSERT_TRUE(cv::imwrite((dir / "all.png").string(), raw));
  for (const bool invalid_65535 : {true, false})
    for (const double metres_per_unit : {0.001, 1.0 / 5000, 0.00025}) {
      DepthReadOptions o;
      o.metres_per_unit = metres_per_unit;
      o.invalid_65535 = invalid_65535;
      const cv::Mat d = ReadDepthPng(dir / "all.png", o);
      const float scale = static_cast<float>(metres_per_unit);
      for (int r = 0; r < raw.rows; ++r)
        for (int c = 0; c < raw.cols; ++c) {
          const uint16_t v = raw.at<uint16_t>(r, c);
          const float want =
              v == 0 || (invalid_65535 && v == 65535) ? 0.f : static_cast<float>(v) * scale;
          ASSERT_EQ(d.at<float>(r, c), want) << v << " " << metres_per_unit;
        }
    }
}

TEST(DepthPng, WriteRoundsToMillimetresAndRoundTrips) {
  fungraph::testing::TempDir dir;
  cv::Mat d(1, 5, CV_32FC1);
  d.at<float>(0, 0) = 1.2344f;
  d.at<float>(0, 1) = -1.f;
  d.at<float>(0, 2) = std::nanf("");
  d.at<float>(0, 3) = 70.f;  // beyond uint16 millimetres
  d.at<float>(0, 4) = 2.5f;
  WriteDepthPngMm(dir / "d.png", d);
  const cv::Mat raw = cv::imread((dir / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<uint16_t>(0, 0), 1234);
  EXPECT_EQ(raw.at<uint16_t>(0, 1), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 2), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 3), 0);
  EXPECT_EQ(raw.at<uint16_t>(0, 4), 2500);
  EXPECT_FLOAT_EQ(ReadDepthPng(dir / "d.png").at<float>(0, 4), 2.5f);
}

TEST(DepthPng, ErrorsNameTheFile) {
  fungraph::testing::TempDir dir;
  ExpectError([&] { ReadDepthPng(dir / "missing.png"); }, ErrorKind::kMissingInput,
              {"missing.png"});
  cv::Mat eight(4, 4, CV_8UC1, cv::Scalar(7));
  ASSERT_TRUE(cv::imwrite((dir / "eight.png").string(), eight));
  ExpectError([&] { ReadDepthPng(dir / "eight.png"); }, ErrorKind::kBadInput,
              {"eight.png", "16-bit"});
  fungraph::testing::WriteText(dir / "junk.png", "this is not a png");
  ExpectError([&] { ReadDepthPng(dir / "junk.png"); }, ErrorKind::kBadInput,
              {"junk.png", "decode"});
}

TEST(ColorImage, PngRoundTripsExactlyJpegApproximately) {
  fungraph::testing::TempDir dir;
  cv::Mat bgr(8, 12, CV_8UC3);
  for (int r = 0; r < bgr.rows; ++r)
    for (int c = 0; c < bgr.cols; ++c) bgr.at<cv::Vec3b>(r, c) = cv::Vec3b(r * 20, c * 20, 100);
  WriteColorImage(dir / "a.png", bgr);
  const cv::Mat png = ReadColorImage(dir / "a.png");
  ASSERT_EQ(png.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(png, bgr, cv::NORM_INF), 0);
  WriteColorImage(dir / "a.jpg", bgr, 100);
  const cv::Mat jpg = ReadColorImage(dir / "a.jpg");
  EXPECT_EQ(jpg.size(), bgr.size());
  EXPECT_LT(cv::norm(jpg, bgr, cv::NORM_L1) / (bgr.total() * 3), 4.0);
  ExpectError([&] { ReadColorImage(dir / "none.jpg"); }, ErrorKind::kMissingInput, {"none.jpg"});
  ExpectError([&] { WriteColorImage(dir / "a.bmpx", bgr); }, ErrorKind::kOutput,
              {"a.bmpx", ".bmpx"});
}

TEST(ColorImage, TruncatedJpegIsBadInputAndDetected) {
  fungraph::testing::TempDir dir;
  cv::Mat bgr(64, 96, CV_8UC3);
  cv::randu(bgr, 0, 255);  // incompressible: the end marker sits far from the cut
  WriteColorImage(dir / "a.jpg", bgr, 95);
  EXPECT_FALSE(JpegIsTruncated(dir / "a.jpg"));
  EXPECT_EQ(ReadColorImage(dir / "a.jpg").size(), bgr.size());
  std::filesystem::resize_file(dir / "a.jpg", std::filesystem::file_size(dir / "a.jpg") / 2);
  EXPECT_TRUE(JpegIsTruncated(dir / "a.jpg"));
  ExpectError([&] { ReadColorImage(dir / "a.jpg"); }, ErrorKind::kBadInput, {"a.jpg", "truncated"});
  // PNGs and absent files are not JPEGs.
  WriteColorImage(dir / "a.png", bgr);
  EXPECT_FALSE(JpegIsTruncated(dir / "a.png"));
  EXPECT_FALSE(JpegIsTruncated(dir / "none.jpg"));
}

}  // namespace
}  // namespace fungraph::io
