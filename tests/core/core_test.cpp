#include <gtest/gtest.h>

#include <cmath>

#include "fungraph/core/affordance.h"
#include "fungraph/core/camera.h"
#include "fungraph/core/error.h"
#include "fungraph/core/geometry.h"
#include "fungraph/core/options.h"
#include "fungraph/core/random.h"

namespace fungraph {
namespace {

TEST(Affordance, ClassIdsFollowTheOfficialOrder) {
  EXPECT_EQ(AffordanceClassId(Affordance::kRotate), 1);
  EXPECT_EQ(AffordanceClassId(Affordance::kUnplug), 9);
  EXPECT_EQ(AffordanceName(Affordance::kHookPull), "hook_pull");
  EXPECT_EQ(AffordanceFromClassId(6), Affordance::kHookTurn);
  EXPECT_FALSE(AffordanceFromClassId(0).has_value());
  EXPECT_FALSE(AffordanceFromClassId(10).has_value());
  int expected = 1;
  for (Affordance a : AllAffordanceClasses()) EXPECT_EQ(AffordanceClassId(a), expected++);
  EXPECT_EQ(ParseAffordance("exclude"), Affordance::kExclude);
}

TEST(Affordance, UnknownLabelListsTheValidOnes) {
  try {
    ParseAffordance("hook_push", "scene_annotations.json");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("scene_annotations.json"), std::string::npos) << message;
    EXPECT_NE(message.find("hook_push"), std::string::npos) << message;
    EXPECT_NE(message.find("pinch_pull"), std::string::npos) << message;
    EXPECT_EQ(e.exit_code(), ExitCode::kBadInput);
  }
}

TEST(Affordance, ClassesNeverIncludeExclude) {
  EXPECT_EQ(ValidAffordanceNames(),
            "rotate, key_press, tip_push, hook_pull, pinch_pull, hook_turn, foot_push, plug_in, "
            "unplug");
  // Annotations may say exclude; the hint offers it apart from the classes.
  try {
    ParseAffordance("hook_push", "a.json");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("unplug (or exclude"), std::string::npos) << message;
  }
}

TEST(Camera, ProjectAndBackProjectAreInverse) {
  const PinholeIntrinsics k{640, 480, 585, 585, 320, 240};
  const Eigen::Vector3d p(0.3, -0.2, 1.7);
  const Eigen::Vector2d uv = ProjectToPixel(k, p);
  EXPECT_NEAR(uv.x(), 585 * 0.3 / 1.7 + 320, 1e-12);
  const Eigen::Vector3d back = BackProject(k, uv.x(), uv.y(), 1.7);
  EXPECT_LT((back - p).norm(), 1e-12);
  EXPECT_EQ(PixelIndex(10.49), 10);
  EXPECT_EQ(PixelIndex(10.5), 11);
  EXPECT_EQ(PixelIndex(-0.5), 0);
  EXPECT_EQ(PixelIndex(-0.51), -1);
}

TEST(Camera, AxisAngleRoundTrip) {
  const Eigen::Vector3d aa(0.1, -0.7, 0.25);
  const Eigen::Matrix3d r = RotationFromAxisAngle(aa);
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT((AxisAngleFromRotation(r) - aa).norm(), 1e-12);
  // Rotation of pi/2 about z maps x to y.
  const Eigen::Vector3d y = RotationFromAxisAngle({0, 0, M_PI / 2}) * Eigen::Vector3d::UnitX();
  EXPECT_LT((y - Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

TEST(Camera, DepthToWorldPointsUsesPoseAndMask) {
  const PinholeIntrinsics k{4, 3, 2, 2, 1.5, 1};
  cv::Mat depth(3, 4, CV_32FC1, cv::Scalar(2.0f));
  depth.at<float>(0, 0) = 0;                  // invalid
  depth.at<float>(0, 1) = std::nanf("");      // invalid
  cv::Mat mask(3, 4, CV_8UC1, cv::Scalar(1));
  mask.at<uint8_t>(2, 3) = 0;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.translation() = Eigen::Vector3d(90, 0, 0);
  std::vector<Eigen::Vector2i> pixels;
  const auto points = DepthToWorldPoints(depth, k, world_from_cam, mask, 1, &pixels);
  ASSERT_EQ(points.size(), 12u - 3u);
  EXPECT_EQ(pixels.front(), Eigen::Vector2i(2, 0));
  EXPECT_NEAR(points.front().x(), 90 + (2 - 1.5) * 2 / 2, 1e-12);
  EXPECT_NEAR(points.front().z(), 2, 1e-12);
}

TEST(Camera, ScaledIntrinsicsKeepPixelCentres) {
  const PinholeIntrinsics k{1920, 1440, 1500, 1500, 959.5, 719.5};
  const PinholeIntrinsics half = k.Scaled(0.5);
  EXPECT_EQ(half.width, 960);
  EXPECT_NEAR(half.cx, 479.5, 1e-12);
}

TEST(Geometry, BoxOverlapAndOrientedBox) {
  const Box2d a{0, 0, 10, 10}, b{5, 5, 15, 15};
  EXPECT_NEAR(IoU(a, b), 25.0 / 175.0, 1e-12);
  EXPECT_NEAR(FractionInside(Box2d{2, 2, 4, 4}, a), 1.0, 1e-12);
  EXPECT_NEAR(FractionInside(b, a), 0.25, 1e-12);
  OrientedBox3d box;
  box.world_from_box.translation() = Eigen::Vector3d(1, 2, 3);
  box.extent_m = Eigen::Vector3d(2, 4, 6);
  EXPECT_TRUE(box.Contains({1.9, 3.9, 5.9}));
  EXPECT_FALSE(box.Contains({2.1, 2, 3}));
  EXPECT_EQ(box.Corners()[7], Eigen::Vector3d(2, 4, 6));
}

TEST(Rng, IsSeededAndStreamed) {
  Rng a(7), b(7), c(7, 1);
  for (int i = 0; i < 5; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    EXPECT_NE(x, c.NextU64());
  }
  Rng n(3);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = n.Normal();
    sum += v;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum / 20000, 0, 0.03);
  EXPECT_NEAR(sum2 / 20000, 1, 0.05);
}

struct DemoOptions {
  double depth_tolerance_m = 0.1;
  int min_count = 3;
  bool enabled = true;
  std::string mode = "fast";
  std::vector<std::string> classes = {"a", "b"};
  static const OptionTable<DemoOptions>& Table() {
    static const OptionTable<DemoOptions> t(
        "demo", {Opt("depth_tolerance_m", &DemoOptions::depth_tolerance_m, "m", "tolerance",
                     AtLeast(0.0)),
                 Opt("min_count", &DemoOptions::min_count, "", "count", AtLeast(1)),
                 Opt("enabled", &DemoOptions::enabled, "", "switch"),
                 Opt("mode", &DemoOptions::mode, "", "mode", OneOf({"fast", "exact"})),
                 Opt("classes", &DemoOptions::classes, "", "class names")});
    return t;
  }
};

TEST(Options, LoadsOverridesAndRecordsWhatWasUsed) {
  Config config = Config::FromJson({{"demo", {{"min_count", 5}}}, {"other", {{"x", 1}}}}, "cfg.json");
  config.AddOverrides({"demo.depth_tolerance_m=0.25", "demo.classes=x,y,z", "demo.enabled=false"});
  const DemoOptions o = config.Get(DemoOptions::Table());
  EXPECT_EQ(o.min_count, 5);
  EXPECT_DOUBLE_EQ(o.depth_tolerance_m, 0.25);
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.classes, (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(config.Used()["demo"]["min_count"], 5);
  EXPECT_EQ(config.UnusedFileGroups(), std::vector<std::string>{"other"});
  EXPECT_NO_THROW(config.CheckOverridesConsumed());
}

TEST(Options, ReportsEveryViolationAtOnce) {
  DemoOptions o;
  try {
    DemoOptions::Table().FromJson(
        {{"min_count", 0}, {"mode", "slow"}, {"depth_tolerance_m", "x"}, {"bogus", 1}}, o, "c.json");
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.exit_code(), ExitCode::kBadConfig);
    for (const char* part : {"c.json", "demo.bogus: unknown key; allowed: depth_tolerance_m",
                             "demo.depth_tolerance_m: wrong type", "demo.min_count: must be >= 1",
                             "demo.mode: must be one of fast, exact"})
      EXPECT_NE(m.find(part), std::string::npos) << part << "\n" << m;
  }
}

TEST(Options, BadOverridesAreUsageErrors) {
  Config config;
  EXPECT_THROW(config.AddOverrides({"nodot=1"}), Error);
  config.AddOverrides({"demo.min_count=2.5"});
  try {
    config.Get(DemoOptions::Table());
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.exit_code(), ExitCode::kUsage);
  }
  Config typo;
  typo.AddOverrides({"dmeo.min_count=2"});
  typo.Get(DemoOptions::Table());
  EXPECT_THROW(typo.CheckOverridesConsumed(), Error);
}

}  // namespace
}  // namespace fungraph
