#pragma once
// gMock matchers for Eigen values that print both values when they fail (EXPECT_TRUE(a.isApprox(b))
// says only "false"):
//   EXPECT_THAT(p, EigenNear(Eigen::Vector3d(1, 2, 3), 1e-9));   // every coefficient within 1e-9
//   EXPECT_THAT(T, IsometryNear(expected, 1e-9));                // rotation and translation

#include <gmock/gmock.h>

#include <Eigen/Geometry>
#include <sstream>
#include <string>

namespace fungraph::testing {

template <class Derived>
std::string EigenText(const Eigen::DenseBase<Derived>& m) {
  std::ostringstream out;
  out.precision(12);
  out << m.transpose().format(
      Eigen::IOFormat(Eigen::FullPrecision, 0, ", ", "; ", "", "", "[", "]"));
  return out.str();
}

// Same shape and every coefficient within `tolerance` (absolute).
MATCHER_P2(EigenNear, expected, tolerance,
           "is within " + ::testing::PrintToString(tolerance) + " of " +
               fungraph::testing::EigenText(expected)) {
  if (arg.rows() != expected.rows() || arg.cols() != expected.cols()) {
    *result_listener << "shape " << arg.rows() << "x" << arg.cols();
    return false;
  }
  const double diff = (arg - expected).cwiseAbs().maxCoeff();
  *result_listener << "is " << fungraph::testing::EigenText(arg) << ", largest difference " << diff;
  return diff <= tolerance;
}

// Both isometries' 4x4 matrices within `tolerance`.
MATCHER_P2(IsometryNear, expected, tolerance,
           "is within " + ::testing::PrintToString(tolerance) + " of the isometry " +
               fungraph::testing::EigenText(expected.matrix())) {
  const double diff = (arg.matrix() - expected.matrix()).cwiseAbs().maxCoeff();
  *result_listener << "is " << fungraph::testing::EigenText(arg.matrix()) << ", largest difference "
                   << diff;
  return diff <= tolerance;
}

}  // namespace fungraph::testing
