#include "fungraph/io/npy.h"

#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;

// A .npy file written by hand: magic, version, header length, dict, then raw data.
std::string NpyBytes(int major, const std::string& dict, const std::string& data) {
  std::string header = dict;
  const size_t prefix = major == 1 ? 10 : 12;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const uint32_t len = static_cast<uint32_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>((len >> 8) & 0xff);
  if (major != 1) {
    out += static_cast<char>((len >> 16) & 0xff);
    out += static_cast<char>(len >> 24);
  }
  return out + header + data;
}

template <typename T>
std::string Raw(std::initializer_list<T> values) {
  std::string s;
  for (T v : values) s.append(reinterpret_cast<const char*>(&v), sizeof(T));
  return s;
}

TEST(Npy, ReadsBoolUint8AndIntegerMasks) {
  std::istringstream b1(NpyBytes(1, "{'descr': '|b1', 'fortran_order': False, 'shape': (4,), }",
                                 std::string("\x01\x00\x00\x01", 4)));
  EXPECT_EQ(ReadNpyMask(b1, "m.npy"), (std::vector<uint8_t>{1, 0, 0, 1}));
  std::istringstream u1(NpyBytes(2, "{'descr': '|u1', 'fortran_order': False, 'shape': (3,), }",
                                 std::string("\x00\x07\x01", 3)));
  EXPECT_EQ(ReadNpyMask(u1, "m.npy"), (std::vector<uint8_t>{0, 1, 1}));
  std::istringstream i8(NpyBytes(3, "{'descr': '<i8', 'fortran_order': False, 'shape': (3,), }",
                                 Raw<int64_t>({0, -5, 1ll << 40})));
  EXPECT_EQ(ReadNpyIntVector(i8, "v.npy"), (std::vector<int64_t>{0, -5, 1ll << 40}));
  std::istringstream i2(NpyBytes(1, "{'descr': '<i2', 'fortran_order': False, 'shape': (2,), }",
                                 Raw<int16_t>({-2, 300})));
  EXPECT_EQ(ReadNpyIntVector(i2, "v.npy"), (std::vector<int64_t>{-2, 300}));
}

TEST(Npy, ReadsMatricesInCAndFortranOrderAndFloat32) {
  std::string c_data, f_data, f4_data;
  for (int i = 0; i < 16; ++i) {
    const double v = i;  // C order: element (i / 4, i % 4) = i
    c_data.append(reinterpret_cast<const char*>(&v), 8);
    const float f = static_cast<float>(i);
    f4_data.append(reinterpret_cast<const char*>(&f), 4);
  }
  std::istringstream c(
      NpyBytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (4, 4), }", c_data));
  const Eigen::Matrix4d m = ReadNpyMatrix4d(c, "t.npy");
  EXPECT_EQ(m(0, 1), 1);
  EXPECT_EQ(m(1, 0), 4);
  EXPECT_EQ(m(3, 2), 14);
  std::istringstream f(
      NpyBytes(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (4, 4), }", c_data));
  const Eigen::Matrix4d mf = ReadNpyMatrix4d(f, "t.npy");
  EXPECT_EQ(mf(1, 0), 1);  // Fortran order: element i is (i % 4, i / 4)
  EXPECT_EQ(mf(0, 1), 4);
  std::istringstream f4(
      NpyBytes(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (4, 4), }", f4_data));
  EXPECT_EQ(ReadNpyMatrix4d(f4, "t.npy"), m);
}

// Found by the npy fuzz target: a shape that is not a tuple (empty, or missing its brackets) was
// cut with substr(1, size - 2) and threw std::out_of_range ("internal error").
TEST(Npy, ShapeThatIsNotATupleIsBadInput) {
  for (const std::string shape : {"", ",4 (,", "(4,", "4,)"}) {
    std::istringstream in(
        NpyBytes(1, "{'descr': '|b1', 'fortran_order': False, 'shape': " + shape + ", }", "\x01"));
    EXPECT_THROW(
        {
          try {
            ReadNpyMask(in, "m.npy");
          } catch (const Error& e) {
            EXPECT_EQ(e.kind(), ErrorKind::kBadInput) << shape;
            EXPECT_EQ(e.file(), "m.npy");
            throw;
          }
        },
        Error)
        << "shape '" << shape << "'";
  }
}

TEST(Npy, WritersRoundTripThroughStreamsAndFiles) {
  const std::vector<uint8_t> mask = {1, 0, 1, 1, 0};
  std::stringstream s;
  WriteNpyMask(s, mask);
  EXPECT_EQ(s.str().size() % 64, mask.size());  // header padded to 64 bytes, as numpy does
  EXPECT_EQ(ReadNpyMask(s, "s"), mask);
  Eigen::Matrix4d m;
  m << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 0, 0, 0, 1;
  m(0, 0) = 0.1 + 0.2;  // not exactly representable in decimal
  fungraph::testing::TempDir dir;
  WriteNpyMatrix4d(dir / "t.npy", m);
  EXPECT_EQ(ReadNpyMatrix4d(dir / "t.npy"), m);
  WriteNpyMask(dir / "m.npy", mask);
  EXPECT_EQ(ReadNpyMask(dir / "m.npy"), mask);
}

TEST(Npy, UnsupportedInputNamesDtypeShapeAndFile) {
  const auto read_mask = [](const std::string& bytes) {
    return [bytes] {
      std::istringstream in(bytes);
      ReadNpyMask(in, "scene_crop_mask.npy");
    };
  };
  ExpectError(read_mask(NpyBytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }",
                                 Raw<double>({1}))),
              ErrorKind::kBadInput, {"scene_crop_mask.npy", "<f8"});
  ExpectError(read_mask(NpyBytes(1, "{'descr': '>i4', 'fortran_order': False, 'shape': (1,), }",
                                 Raw<int32_t>({1}))),
              ErrorKind::kBadInput, {"scene_crop_mask.npy", ">i4"});
  ExpectError(read_mask(NpyBytes(1, "{'descr': '|b1', 'fortran_order': False, 'shape': (2, 2), }",
                                 "\1\1\1\1")),
              ErrorKind::kBadInput, {"scene_crop_mask.npy", "(2, 2)"});
  ExpectError(
      read_mask(NpyBytes(1, "{'descr': '|b1', 'fortran_order': False, 'shape': (8,), }", "\1\1")),
      ErrorKind::kBadInput, {"scene_crop_mask.npy", "truncated", "2 of 8"});
  ExpectError(read_mask("PK\3\4 not numpy"), ErrorKind::kBadInput,
              {"scene_crop_mask.npy", "magic"});
  ExpectError(
      read_mask(NpyBytes(4, "{'descr': '|b1', 'fortran_order': False, 'shape': (1,), }", "\1")),
      ErrorKind::kBadInput, {"scene_crop_mask.npy", "version", "4"});
  ExpectError(
      [] {
        std::istringstream in(
            NpyBytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }",
                     std::string(72, '\0')));
        ReadNpyMatrix4d(in, "v_transform.npy");
      },
      ErrorKind::kBadInput, {"v_transform.npy", "(3, 3)"});
  ExpectError(
      [] {
        std::istringstream in(
            NpyBytes(1, "{'descr': '<i8', 'fortran_order': False, 'shape': (4, 4), }",
                     std::string(128, '\0')));
        ReadNpyMatrix4d(in, "v_transform.npy");
      },
      ErrorKind::kBadInput, {"v_transform.npy", "<i8"});
  ExpectError([] { ReadNpyMask(std::filesystem::path("/nonexistent/m.npy")); },
              ErrorKind::kMissingInput, {"/nonexistent/m.npy"});
}

}  // namespace
}  // namespace fungraph::io
