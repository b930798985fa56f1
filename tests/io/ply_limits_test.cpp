// PLY list counts and colours that would have been undefined behaviour (found by reading the
// reader for the fuzz targets, docs/fuzzing.md): clear errors or clamped values now.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>

#include "fungraph/core/error.h"
#include "fungraph/io/ply.h"

namespace fungraph::io {
namespace {

std::string BinaryFaceWithFloatCount(float count) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list float int vertex_indices\nend_header\n";
  const float xyz[3] = {0, 0, 0};
  s.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  s.append(reinterpret_cast<const char*>(&count), sizeof count);
  return s;
}

TEST(PlyLimits, NanHugeAndFractionalListCountsAreBadInput) {
  for (const float count : {std::numeric_limits<float>::quiet_NaN(), 1e30f, 4.5f}) {
    std::istringstream in(BinaryFaceWithFloatCount(count));
    EXPECT_THROW(ReadPlyMesh(in, "f.ply"), Error) << count;
  }
}

TEST(PlyLimits, AsciiListCountBeyondTwoToThe32IsBadInput) {
  std::istringstream in(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1e300 0 0 0\n");
  try {
    ReadPlyMesh(in, "f.ply");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad list count"), std::string::npos) << e.what();
  }
}

TEST(PlyLimits, NanFloatColourIsZero) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nproperty float red\nproperty float green\n"
      "property float blue\nend_header\n";
  const float v[6] = {0, 0, 0, std::numeric_limits<float>::quiet_NaN(), 2.0f, 0.5f};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  std::istringstream in(s);
  const PointCloud cloud = ReadPly(in, "f.ply");
  ASSERT_EQ(cloud.colors_rgb.size(), 1u);
  EXPECT_EQ(cloud.colors_rgb[0][0], 0);
  EXPECT_EQ(cloud.colors_rgb[0][1], 255);
  EXPECT_EQ(cloud.colors_rgb[0][2], 128);
}

}  // namespace
}  // namespace fungraph::io
