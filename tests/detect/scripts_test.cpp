// scripts/detect_gpu.py cannot run here (it needs a GPU, ultralytics, SAM2 and CLIP weights), so
// the tests byte-compile it and run its model-free --self-test, whose file must satisfy
// fungraph's C++ reader: the bridge is tested from both sides.
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/core.hpp>

#include "fungraph/detect/detections_io.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

bool HavePython() { return std::system("python3 -c pass > /dev/null 2>&1") == 0; }

TEST(DetectGpuScript, ByteCompiles) {
  if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  testing::TempDir cache;
  const std::string cmd = "PYTHONPYCACHEPREFIX='" + cache.path().string() +
                          "' python3 -m py_compile '" +
                          (testing::SourceDir() / "scripts" / "detect_gpu.py").string() + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

TEST(DetectGpuScript, SelfTestFileReadsBack) {
  if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  testing::TempDir dir;
  const auto out = dir / "selftest.jsonl";
  const std::string cmd = "PYTHONDONTWRITEBYTECODE=1 python3 '" +
                          (testing::SourceDir() / "scripts" / "detect_gpu.py").string() +
                          "' --self-test '" + out.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const DetectionsFile file = ReadDetectionsFile(out);
  EXPECT_EQ(file.header.producer, "detect_gpu.py --self-test");
  ASSERT_EQ(file.frames.size(), 2u);
  const auto& f = file.frames[0];
  EXPECT_EQ(f.frame_id, "3081.960");
  ASSERT_EQ(f.detections.size(), 2u);
  const Detection& cabinet = f.detections[0];
  EXPECT_EQ(cabinet.label, "cabinet");
  EXPECT_EQ(cabinet.box_px, (Box2d{0.5, -0.5, 2.5, 1.5}));
  // The script's mask: rows 0-1, cols 1-2 of a 3x4 image.
  cv::Mat expected = cv::Mat::zeros(3, 4, CV_8UC1);
  expected(cv::Rect(1, 0, 2, 2)).setTo(255);
  ASSERT_EQ(cabinet.mask.size(), expected.size());
  EXPECT_EQ(cv::countNonZero(cabinet.mask != expected), 0);
  EXPECT_EQ(cabinet.feature, (std::vector<float>{0.6f, 0.8f}));
  const Detection& handle = f.detections[1];
  EXPECT_EQ(handle.kind, DetectionKind::kElement);
  EXPECT_EQ(handle.affordance, Affordance::kHookPull);
  EXPECT_EQ(handle.box_px.x_max, 3.5);  // the writer clipped 4.2 to the image width
  EXPECT_TRUE(file.frames[1].detections.empty());
}

}  // namespace
}  // namespace fungraph::detect
