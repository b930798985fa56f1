// The Eigen matchers of tests/support fail on a difference and print both values.
#include "support/eigen_matchers.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace fungraph::testing {
namespace {

TEST(EigenMatchers, AcceptWithinToleranceAndExplainAMiss) {
  const Eigen::Vector3d a(1, 2, 3);
  EXPECT_THAT(a, EigenNear(Eigen::Vector3d(1, 2, 3 + 1e-13), 1e-12));
  EXPECT_THAT(a, ::testing::Not(EigenNear(Eigen::Vector3d(1, 2, 3.1), 1e-3)));
  ::testing::StringMatchResultListener listener;
  EXPECT_FALSE(
      ::testing::ExplainMatchResult(EigenNear(Eigen::Vector3d(1, 2, 4), 1e-3), a, &listener));
  EXPECT_NE(listener.str().find("[1, 2, 3]"), std::string::npos) << listener.str();
  EXPECT_NE(listener.str().find("largest difference 1"), std::string::npos) << listener.str();
  Eigen::Isometry3d shifted = Eigen::Isometry3d::Identity();
  shifted.translation() = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_THAT(shifted, ::testing::Not(IsometryNear(Eigen::Isometry3d::Identity(), 1e-3)));
  EXPECT_THAT(shifted, IsometryNear(shifted, 0));
}

}  // namespace
}  // namespace fungraph::testing
