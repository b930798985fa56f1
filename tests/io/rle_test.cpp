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

}  // namespace
}  // namespace fungraph::io
