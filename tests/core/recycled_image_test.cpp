#include "fungraph/core/recycled_image.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

namespace fungraph {
namespace {

TEST(RecycledZeroImage, IsZeroContinuousAndOfItsType) {
  for (const int type : {CV_8UC1, CV_16UC1, CV_32FC3}) {
    const cv::Mat m = RecycledZeroImage(480, 641, type);  // odd width: no padding in the step
    ASSERT_EQ(m.size(), cv::Size(641, 480));
    ASSERT_EQ(m.type(), type);
    EXPECT_TRUE(m.isContinuous());
    EXPECT_EQ(m.step[0], 641 * m.elemSize());
    EXPECT_EQ(cv::countNonZero(m.reshape(1)), 0);
  }
  EXPECT_TRUE(RecycledZeroImage(0, 5, CV_8UC1).empty());
}

TEST(RecycledZeroImage, AReusedBufferIsClearedAgain) {
  const uchar* first = nullptr;
  {
    cv::Mat m = RecycledZeroImage(1440, 1920, CV_8UC1);
    first = m.data;
    m.setTo(255);
  }
  const size_t free_now = RecycledImageFreeBytes();
  EXPECT_GE(free_now, size_t{1440} * 1920);
  const cv::Mat again = RecycledZeroImage(1440, 1920, CV_8UC1);
  EXPECT_EQ(again.data, first) << "the freed buffer was not reused";
  EXPECT_EQ(RecycledImageFreeBytes(), free_now - size_t{1440} * 1920);
  EXPECT_EQ(cv::countNonZero(again), 0);
}

TEST(RecycledZeroImage, CopiesShareTheDataAndOutliveTheOriginal) {
  cv::Mat copy, clone;
  {
    cv::Mat m = RecycledZeroImage(1024, 1024, CV_8UC1);
    m.at<uint8_t>(3, 5) = 255;
    copy = m;
    clone = m.clone();
    copy.at<uint8_t>(0, 0) = 1;
    EXPECT_EQ(m.at<uint8_t>(0, 0), 1);  // shared
    EXPECT_EQ(clone.at<uint8_t>(0, 0), 0);
  }
  EXPECT_EQ(cv::countNonZero(copy), 2);
  const cv::Mat roi = copy(cv::Rect(2, 2, 10, 10));
  copy.release();
  const cv::Mat other = RecycledZeroImage(1024, 1024, CV_8UC1);  // must not get roi's buffer
  EXPECT_EQ(roi.at<uint8_t>(1, 3), 255);
  EXPECT_EQ(cv::countNonZero(other), 0);
}

TEST(RecycledZeroImage, TheFreeListStaysWithinItsBound) {
  {
    std::vector<cv::Mat> many;
    for (int i = 0; i < 40; ++i) many.push_back(RecycledZeroImage(1440, 1920, CV_8UC1));
  }  // 110 MB freed at once
  EXPECT_LE(RecycledImageFreeBytes(), kRecycledImageMaxFreeBytes);
  EXPECT_GE(RecycledImageFreeBytes(), kRecycledImageMaxFreeBytes - size_t{1440} * 1920);
}

TEST(RecycledZeroImage, ThreadsTakeAndGiveBuffersSafely) {
  std::vector<std::thread> threads;
  std::vector<int> dirty(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([t, &dirty] {
      for (int i = 0; i < 200; ++i) {
        cv::Mat m = RecycledZeroImage(300 + (i % 3), 400, CV_8UC1);
        dirty[t] += cv::countNonZero(m);
        m.setTo(t + 1);
      }
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(dirty, std::vector<int>(4, 0));
}

}  // namespace
}  // namespace fungraph
