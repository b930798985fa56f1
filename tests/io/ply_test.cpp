#include "fungraph/io/ply.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "fungraph/core/random.h"
#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;

template <typename T>
void Put(std::string& s, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  s.append(b, sizeof(T));
}

TEST(Ply, AsciiWithExtraPropertiesAndElementsKeepsVertexOrder) {
  std::istringstream in(
      "ply\r\nformat ascii 1.0\ncomment made by hand\nobj_info x\n"
      "element camera 1\nproperty float f\n"
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property uchar alpha\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0.5\n"
      "1 2 3 0 10 20 30 255\n"
      "-4.5 5e-1 90.25 1 40 50 60 255\n"
      "7 8 9 0 70 80 90 255\n"
      "3 0 1 2\n");
  const PointCloud cloud = ReadPly(in, "scan.ply");
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(-4.5, 0.5, 90.25));
  EXPECT_EQ(cloud.positions[2], Eigen::Vector3d(7, 8, 9));
  ASSERT_TRUE(cloud.has_colors());
  EXPECT_EQ(cloud.colors_rgb[1], (Rgb8{40, 50, 60}));
}

TEST(Ply, BinaryLittleEndianFloatXyzUcharRgbWithExtraProperty) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float intensity\nend_header\n";
  const float xyz[2][3] = {{1.5f, -2.25f, 94.4f}, {0.f, 1e-3f, 89.2f}};
  for (int i = 0; i < 2; ++i) {
    for (float v : xyz[i]) Put(s, v);
    Put<uint8_t>(s, 10 + i);
    Put<uint8_t>(s, 20 + i);
    Put<uint8_t>(s, 255);
    Put(s, 0.75f);
  }
  std::istringstream in(s);
  const PointCloud cloud = ReadPly(in, "scan.ply");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0], Eigen::Vector3d(1.5f, -2.25f, 94.4f));
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(0.f, 1e-3f, 89.2f));
  EXPECT_EQ(cloud.colors_rgb[0], (Rgb8{10, 20, 255}));
  EXPECT_EQ(cloud.colors_rgb[1], (Rgb8{11, 21, 255}));
}

TEST(Ply, BinaryBigEndianDoubleXyzFloatColors) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
      "property double z\nproperty float red\nproperty float green\nproperty float "
      "blue\nend_header\n";
  const double xyz[2][3] = {{90.123456789012, -1, 2}, {3, 4, 5}};
  const float rgb[2][3] = {{0.f, 0.5f, 1.f}, {1.f, 0.2f, 0.f}};
  for (int i = 0; i < 2; ++i) {
    for (double v : xyz[i]) Put(s, v, true);
    for (float v : rgb[i]) Put(s, v, true);
  }
  std::istringstream in(s);
  const PointCloud cloud = ReadPly(in, "be.ply");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[0].x(), 90.123456789012);  // double precision kept
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(3, 4, 5));
  EXPECT_EQ(cloud.colors_rgb[0], (Rgb8{0, 128, 255}));
  EXPECT_EQ(cloud.colors_rgb[1], (Rgb8{255, 51, 0}));
}

TEST(Ply, ListPropertyInsideTheVertexElementIsSkipped) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty list uchar int tags\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  Put<uint8_t>(s, 2);
  Put<int32_t>(s, 7);
  Put<int32_t>(s, 8);
  for (float v : {1.f, 2.f, 3.f}) Put(s, v);
  Put<uint8_t>(s, 0);
  for (float v : {4.f, 5.f, 6.f}) Put(s, v);
  std::istringstream in(s);
  const PointCloud cloud = ReadPly(in, "tags.ply");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.positions[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_FALSE(cloud.has_colors());
}

PointCloud RandomCloud(size_t n, bool colors, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud;
  for (size_t i = 0; i < n; ++i) {
    cloud.positions.emplace_back(rng.Uniform(-10, 10), rng.Uniform(-10, 10), rng.Uniform(89, 95));
    if (colors)
      cloud.colors_rgb.push_back({static_cast<uint8_t>(rng.Index(256)),
                                  static_cast<uint8_t>(rng.Index(256)),
                                  static_cast<uint8_t>(rng.Index(256))});
  }
  return cloud;
}

TEST(Ply, BinaryAndAsciiWritersRoundTripExactly) {
  for (bool colors : {false, true})
    for (PlyFormat format : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
      const PointCloud cloud = RandomCloud(1000, colors, colors ? 1 : 2);
      std::stringstream s;
      WritePly(s, cloud, format);
      const PointCloud back = ReadPly(s, "s");
      EXPECT_EQ(back.positions, cloud.positions);
      EXPECT_EQ(back.colors_rgb, cloud.colors_rgb);
    }
  fungraph::testing::TempDir dir;
  const PointCloud cloud = RandomCloud(10, true, 3);
  WritePly(dir / "c.ply", cloud);
  EXPECT_EQ(ReadPly(dir / "c.ply").positions, cloud.positions);
  const PlyHeaderInfo info = ReadPlyHeader(dir / "c.ply");
  EXPECT_EQ(info.format, "binary_little_endian");
  EXPECT_EQ(info.vertex_count, 10u);
  EXPECT_TRUE(info.has_colors);
  EXPECT_TRUE(info.xyz_is_double);
  EXPECT_EQ(info.face_count, 0u);
}

TEST(Ply, MeshWriterAddsFacesAndReadsBack) {
  TriangleMesh mesh;
  mesh.vertices = RandomCloud(4, true, 4);
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  fungraph::testing::TempDir dir;
  WritePlyMesh(dir / "m.ply", mesh);
  const std::string text = fungraph::testing::ReadText(dir / "m.ply");
  EXPECT_NE(text.find("element face 2\nproperty list uchar int vertex_indices\n"),
            std::string::npos);
  const PlyHeaderInfo info = ReadPlyHeader(dir / "m.ply");
  EXPECT_EQ(info.face_count, 2u);
  const TriangleMesh back = ReadPlyMesh(dir / "m.ply");
  EXPECT_EQ(back.vertices.positions, mesh.vertices.positions);
  EXPECT_EQ(back.triangles, mesh.triangles);
  EXPECT_EQ(ReadPly(dir / "m.ply").size(), 4u);  // faces are skipped by the point reader
  // A quad in ascii is fan-triangulated.
  std::istringstream quad(
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "element face 1\nproperty list uchar uint vertex_index\nend_header\n"
      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
  EXPECT_EQ(ReadPlyMesh(quad, "q.ply").triangles,
            (std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 2, 3}}));
}

TEST(Ply, TruncatedBinaryNamesFileAndByteCounts) {
  const PointCloud cloud = RandomCloud(100, true, 5);
  std::stringstream s;
  WritePly(s, cloud);
  const std::string full = s.str();
  std::istringstream cut(full.substr(0, full.size() - 10));
  ExpectError([&] { ReadPly(cut, "/data/420673_laser_scan.ply"); }, ErrorKind::kBadInput,
              {"/data/420673_laser_scan.ply", "truncated", "100 vertices", "2690 of 2700 bytes"});
}

TEST(Ply, TruncatedAsciiNamesFile) {
  std::istringstream in(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "end_header\n1 2 3\n4 5 6\n7 8\n");
  ExpectError([&] { ReadPly(in, "short.ply"); }, ErrorKind::kBadInput,
              {"short.ply", "truncated", "vertex"});
  std::istringstream garbage(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "end_header\n1 2 zz\n");
  ExpectError([&] { ReadPly(garbage, "g.ply"); }, ErrorKind::kBadInput,
              {"g.ply", "zz", "data line 1"});
}

TEST(Ply, BadHeadersNameFileAndLine) {
  const auto read = [](const std::string& text) {
    return [text] {
      std::istringstream in(text);
      ReadPly(in, "bad.ply");
    };
  };
  ExpectError(read("PLY\nformat ascii 1.0\nend_header\n"), ErrorKind::kBadInput,
              {"bad.ply", "'ply'", "PLY"});
  ExpectError(read("ply\nformat binary_middle_endian 1.0\nend_header\n"), ErrorKind::kBadInput,
              {"bad.ply", "binary_middle_endian", "line 2"});
  ExpectError(read("ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n"),
              ErrorKind::kBadInput, {"bad.ply", "float128", "line 4"});
  ExpectError(read("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"),
              ErrorKind::kBadInput, {"bad.ply", "end_header"});
  ExpectError(read("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"), ErrorKind::kBadInput,
              {"bad.ply", "-3"});
  ExpectError(read("ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int "
                   "vertex_indices\nend_header\n"),
              ErrorKind::kBadInput, {"bad.ply", "no 'vertex' element"});
  ExpectError(read("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float "
                   "y\nend_header\n1 2\n"),
              ErrorKind::kBadInput, {"bad.ply", "x, y or z"});
  ExpectError([] { ReadPly(std::filesystem::path("/nonexistent/scan.ply")); },
              ErrorKind::kMissingInput, {"/nonexistent/scan.ply"});
}

TEST(Ply, NonFiniteCoordinateNamesVertexAndValue) {
  std::istringstream in(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float "
      "z\n"
      "end_header\n1 2 3\n4 nan 6\n7 8 9\n");
  ExpectError([&] { ReadPly(in, "scan.ply"); }, ErrorKind::kBadInput,
              {"scan.ply", "vertex 1", "nan"});
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  Put(s, 1.f);
  Put(s, INFINITY);
  Put(s, 2.f);
  std::istringstream bin(s);
  ExpectError([&] { ReadPly(bin, "scan.ply"); }, ErrorKind::kBadInput,
              {"scan.ply", "vertex 0", "inf"});
}

TEST(Ply, UnknownVersionAbsurdCountsAndCoordinatesAreBadInput) {
  const auto read = [](const std::string& text) {
    return [text] {
      std::istringstream in(text);
      ReadPly(in, "bad.ply");
    };
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  ExpectError(read("ply\nformat ascii 2.0\nelement vertex 0\n" + xyz + "end_header\n"),
              ErrorKind::kBadInput, {"bad.ply", "version", "2.0"});
  ExpectError(read("ply\nformat ascii\nelement vertex 0\n" + xyz + "end_header\n"),
              ErrorKind::kBadInput, {"bad.ply", "version"});
  // A header promising 4 billion vertices over a 6-byte body fails at once, before allocating.
  ExpectError(
      read("ply\nformat ascii 1.0\nelement vertex 4000000000\n" + xyz + "end_header\n1 2 3\n"),
      ErrorKind::kBadInput, {"bad.ply", "truncated", "4000000000"});
  ExpectError(
      read("ply\nformat ascii 1.0\nelement vertex 99999999999999999\n" + xyz + "end_header\n"),
      ErrorKind::kBadInput, {"bad.ply", "absurd", "99999999999999999"});
  ExpectError(
      read("ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n1 2 3\n1e300 0 0\n"),
      ErrorKind::kBadInput, {"bad.ply", "vertex 1", "1e+300", "1e6"});
  // 1e5 m is large but plausible.
  std::istringstream ok("ply\nformat ascii 1.0\nelement vertex 1\n" + xyz +
                        "end_header\n100000 -100000 3\n");
  EXPECT_EQ(ReadPly(ok, "ok.ply").size(), 1u);
}

TEST(Ply, VertexCountChecksTheWholeFileInBlocks) {
  const fungraph::testing::TempDir dir;
  const auto path = dir.path() / "scan.ply";
  // More rows than one 4 MB block, so the check crosses block boundaries.
  PointCloud cloud = RandomCloud(200000, true, 11);
  WritePly(path, cloud);
  EXPECT_EQ(ReadPlyVertexCount(path), cloud.size());
  cloud.positions[170000].y() = NAN;
  WritePly(path, cloud);
  ExpectError([&] { ReadPlyVertexCount(path); }, ErrorKind::kBadInput,
              {path.string(), "vertex 170000", "nan"});
  cloud.positions[170000].y() = 1e300;
  WritePly(path, cloud, PlyFormat::kAscii);
  ExpectError([&] { ReadPlyVertexCount(path); }, ErrorKind::kBadInput,
              {path.string(), "vertex 170000", "1e+300"});
  // Header-only files: a count with no body is truncated; no vertices at all is no scan.
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n";
  fungraph::testing::WriteText(path, header);
  ExpectError([&] { ReadPlyVertexCount(path); }, ErrorKind::kBadInput,
              {path.string(), "truncated", "4000000000 vertices"});
  WritePly(path, PointCloud{});
  ExpectError([&] { ReadPlyVertexCount(path); }, ErrorKind::kBadInput,
              {path.string(), "no vertices"});
  ExpectError([&] { ReadPlyVertexCount(dir.path() / "absent.ply"); }, ErrorKind::kMissingInput,
              {"absent.ply"});
}

}  // namespace
}  // namespace fungraph::io
