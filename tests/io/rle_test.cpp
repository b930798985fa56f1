#include "fungraph/io/rle.h"

#include <gtest/gtest.h>

#include "fungraph/core/random.h"
#include "io_test_util.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;

TEST(SceneFun3DRle, EncodesTheDocumentedExample) {
  const std::vector<uint8_t> mask = {0, 1, 1, 0, 0, 1, 1, 1, 0, 1, 1, 0};
  EXPECT_EQ(EncodeRle(mask), "2 2 6 3 10 2");
  EXPECT_EQ(DecodeRle("2 2 6 3 10 2", mask.size(), "x.txt"), mask);
  EXPECT_EQ(DecodeRleIndices("2 2 6 3 10 2", mask.size(), "x.txt"),
            (std::vector<uint32_t>{1, 2, 5, 6, 7, 9, 10}));
}

TEST(SceneFun3DRle, EmptyMaskIsAnEmptyLine) {
  EXPECT_EQ(EncodeRle(std::vector<uint8_t>(5, 0)), "");
  EXPECT_EQ(EncodeRle({}), "");
  EXPECT_EQ(DecodeRle("", 4, "x"), std::vector<uint8_t>(4, 0));
  EXPECT_EQ(DecodeRle("\n", 4, "x"), std::vector<uint8_t>(4, 0));
  EXPECT_EQ(EncodeRle({1, 1, 1}), "1 3");  // run touching both ends
}

TEST(SceneFun3DRle, RandomMasksRoundTrip) {
  for (uint64_t trial = 0; trial < 50; ++trial) {
    Rng rng(7, trial);
    std::vector<uint8_t> mask(rng.Int(0, 300));
    const double p = rng.Uniform();
    for (auto& m : mask) m = rng.Bernoulli(p) ? 1 : 0;
    const std::string text = EncodeRle(mask);
    EXPECT_EQ(DecodeRle(text, mask.size(), "r"), mask) << text;
    std::vector<uint32_t> expected;
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) expected.push_back(static_cast<uint32_t>(i));
    EXPECT_EQ(DecodeRleIndices(text, mask.size(), "r"), expected);
  }
}

TEST(SceneFun3DRle, MalformedInputNamesFileAndValue) {
  ExpectError([] { DecodeRle("1 2 3", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "odd", "3 values"});
  ExpectError([] { DecodeRle("1 x2", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "x2"});
  ExpectError([] { DecodeRle("9 3", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "9 3", "10"});
  ExpectError([] { DecodeRleIndices("0 3", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "1-based"});
  ExpectError([] { DecodeRle("1 4 3 2", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "overlap", "3 2"});
  ExpectError([] { DecodeRle("2 0", 10, "pred_000.txt"); }, ErrorKind::kBadInput,
              {"pred_000.txt", "length"});
  EXPECT_EQ(DecodeRle("8 3", 10, "ok").back(), 1);  // a run ending exactly at the last vertex
}

// The official decoder (numpy): s = start - 1, e = s + length, mask[s:e] = 1 with Python slice
// rules over n = 10 vertices. Expected sets computed by hand (and with Python's list slicing).
TEST(SceneFun3DRle, NumpyDecodingOfNonCanonicalMasks) {
  using V = std::vector<uint32_t>;
  const auto dec = [](const char* text, RleLeniencies* notes = nullptr) {
    return DecodeRleIndicesNumpy(text, 10, "m.txt", notes);
  };
  RleLeniencies n;
  EXPECT_EQ(dec("2 2 6 3 10 2", &n), (V{1, 2, 5, 6, 7, 9}));  // 10 2: [9, 11) clipped to {9}
  EXPECT_TRUE(n.past_end);
  n = {};
  EXPECT_EQ(dec("2 2 6 3 9 2", &n), (V{1, 2, 5, 6, 7, 8, 9}));
  EXPECT_FALSE(n.any());  // canonical
  n = {};
  EXPECT_EQ(dec("8 5", &n), (V{7, 8, 9}));  // [7, 12) clipped at 10
  EXPECT_TRUE(n.past_end);
  EXPECT_FALSE(n.unsorted || n.overlap || n.odd_token);
  n = {};
  EXPECT_EQ(dec("11 2", &n), V{});  // [10, 12): nothing left
  EXPECT_TRUE(n.past_end);
  n = {};
  EXPECT_EQ(dec("5 2 1 2", &n), (V{0, 1, 4, 5}));  // any order
  EXPECT_TRUE(n.unsorted);
  EXPECT_FALSE(n.overlap);
  n = {};
  EXPECT_EQ(dec("1 4 3 3", &n), (V{0, 1, 2, 3, 4}));  // overlap: union
  EXPECT_TRUE(n.overlap);
  EXPECT_FALSE(n.unsorted);
  n = {};
  EXPECT_EQ(dec("4 3 1 5", &n), (V{0, 1, 2, 3, 4, 5}));  // unsorted and overlapping
  EXPECT_TRUE(n.overlap && n.unsorted);
  n = {};
  EXPECT_EQ(dec("1 2 3", &n), (V{0, 1}));  // odd trailing value ignored
  EXPECT_TRUE(n.odd_token);
  n = {};
  EXPECT_EQ(dec("1 2\n5 1\n", &n), (V{0, 1, 4}));  // any whitespace, canonical
  EXPECT_FALSE(n.any());
  // `0 k`: s = -1, so mask[-1:k-1] = mask[9:k-1]: empty unless k - 1 > 9.
  for (const char* text : {"0 1", "0 2", "0 5", "0 10", "0 0"}) {
    n = {};
    EXPECT_EQ(dec(text, &n), V{}) << text;
    EXPECT_TRUE(n.start_below_1) << text;
  }
  EXPECT_EQ(dec("0 11"), V{9});
  EXPECT_EQ(dec("0 12"), V{9});
  EXPECT_EQ(dec("-2 5"), V{});            // mask[-3:2] = mask[7:2]
  EXPECT_EQ(dec("-2 14"), (V{7, 8, 9}));  // mask[-3:11] = mask[7:10]
  EXPECT_EQ(dec("-12 3"), V{});           // mask[-13:-10] = mask[0:0]
  EXPECT_EQ(dec("-12 14"), V{0});         // mask[-13:1] = mask[0:1]
  n = {};
  EXPECT_EQ(dec("3 0 3 -1", &n), V{});  // empty runs
  EXPECT_TRUE(n.length_below_1);
  EXPECT_EQ(dec("+3 2 003 1"), (V{2, 3}));  // numpy's int(): sign, leading zeros
  EXPECT_EQ(dec(""), V{});
  ExpectError([] { DecodeRleIndicesNumpy("1 x", 10, "m.txt"); }, ErrorKind::kBadInput,
              {"m.txt", "x"});
  ExpectError([] { DecodeRleIndicesNumpy("1.5 2", 10, "m.txt"); }, ErrorKind::kBadInput,
              {"m.txt", "1.5"});
  ExpectError([] { DecodeRleIndicesNumpy("99999999999999999999 1", 10, "m.txt"); },
              ErrorKind::kBadInput, {"m.txt", "int64"});
}

// Canonical masks decode the same both ways.
TEST(SceneFun3DRle, NumpyDecodingAgreesOnCanonicalMasks) {
  for (uint64_t trial = 0; trial < 200; ++trial) {
    Rng rng(11, trial);
    std::vector<uint8_t> mask(rng.Int(1, 60));
    for (auto& m : mask) m = rng.Bernoulli(0.5) ? 1 : 0;
    const std::string text = EncodeRle(mask);
    RleLeniencies n;
    EXPECT_EQ(DecodeRleIndicesNumpy(text, mask.size(), "r", &n),
              DecodeRleIndices(text, mask.size(), "r"));
    EXPECT_FALSE(n.any()) << text;
  }
}

}  // namespace
}  // namespace fungraph::io
