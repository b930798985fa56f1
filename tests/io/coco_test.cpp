#include "fungraph/io/coco.h"

#include <gtest/gtest.h>

#include "fungraph/core/random.h"
#include "fungraph/io/files.h"
#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;
using nlohmann::json;

TEST(Coco, ReadsTheRealSahiFixtureKeepingTheStoredArea) {
  const auto dir = fungraph::testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(dir, "sahi-terrain1");
  const CocoDataset d = ReadCoco(dir / "terrain1_coco.json");
  ASSERT_EQ(d.images.size(), 1u);
  EXPECT_EQ(d.images[0].file_name, "terrain1.jpg");
  EXPECT_EQ(d.images[0].width, 2048);
  EXPECT_EQ(d.images[0].height, 1365);
  ASSERT_EQ(d.categories.size(), 1u);
  EXPECT_EQ(d.categories[0].name, "human");
  EXPECT_EQ(d.categories[0].supercategory, "human");
  ASSERT_EQ(d.annotations.size(), 7u);
  const CocoAnnotation& a = d.annotations[0];
  EXPECT_EQ(a.id, 1);
  EXPECT_EQ(a.bbox[0], 491);
  EXPECT_EQ(a.bbox[1], 1035);
  EXPECT_EQ(a.bbox[2], 153);
  EXPECT_EQ(a.bbox[3], 182);
  EXPECT_EQ(a.area, 2795520);  // the fixture's (wrong) stored area, kept as given
  EXPECT_EQ(a.segmentation,
            json::parse("[[491.0, 1035.0, 644.0, 1035.0, 644.0, 1217.0, 491.0, 1217.0]]"));
  EXPECT_EQ(d.annotations[6].bbox[0], 1323);
}

TEST(Coco, RoundTripKeepsExtraKeysInfoAndSegmentation) {
  TempDir dir;
  WriteText(dir / "c.json", R"({"info": {"year": 2025}, "licenses": [{"id": 1}],
    "images": [{"id": 3, "file_name": "a.jpg", "width": 640, "height": 480, "date_captured": "x"}],
    "categories": [{"id": 1, "name": "handle"}],
    "annotations": [{"id": 9, "image_id": 3, "category_id": 1, "bbox": [1.5, 2, 30, 40], "area": 1200,
                     "iscrowd": 1, "segmentation": {"size": [480, 640], "counts": "abc"}, "score_hint": 0.5},
                    {"id": 10, "image_id": 3, "category_id": 1, "bbox": [0, 0, 1, 1]}]})");
  const CocoDataset d = ReadCoco(dir / "c.json");
  EXPECT_EQ(d.images[0].extra["date_captured"], "x");
  EXPECT_EQ(d.annotations[0].extra["score_hint"], 0.5);
  EXPECT_EQ(d.annotations[0].iscrowd, 1);
  EXPECT_EQ(d.annotations[1].area, 1);  // absent: box area
  EXPECT_TRUE(d.annotations[1].segmentation.is_null());
  EXPECT_EQ(d.extra["licenses"][0]["id"], 1);
  WriteCoco(dir / "d.json", d);
  const json back = ReadJsonFile(dir / "d.json");
  EXPECT_EQ(back["info"]["year"], 2025);
  EXPECT_EQ(back["licenses"][0]["id"], 1);
  EXPECT_EQ(back["images"][0]["date_captured"], "x");
  EXPECT_EQ(back["annotations"][0]["segmentation"]["counts"], "abc");
  EXPECT_EQ(back["annotations"][0]["score_hint"], 0.5);
  EXPECT_EQ(back["annotations"][1]["segmentation"], json::array());  // pycocotools needs the key
  EXPECT_EQ(back["categories"][0]["supercategory"], "");
  const CocoDataset again = ReadCoco(dir / "d.json");
  EXPECT_EQ(CocoToJson(again), CocoToJson(d));
}

TEST(Coco, ErrorsNameFileAndValue) {
  TempDir dir;
  WriteText(dir / "a.json",
            R"({"images": [{"id": 1, "file_name": "a.jpg", "width": 10, "height": 10}],
    "categories": [{"id": 1, "name": "x"}],
    "annotations": [{"id": 1, "image_id": 2, "category_id": 1, "bbox": [0, 0, 1, 1]}]})");
  ExpectError([&] { ReadCoco(dir / "a.json"); }, ErrorKind::kBadInput, {"a.json", "image_id", "2"});
  WriteText(dir / "b.json",
            R"({"images": [{"id": 1, "file_name": "a.jpg", "width": 10, "height": 10}],
    "annotations": [{"id": 1, "image_id": 1, "category_id": 1, "bbox": [0, 0, 1]}]})");
  ExpectError([&] { ReadCoco(dir / "b.json"); }, ErrorKind::kBadInput,
              {"b.json", "bbox", "[0,0,1]"});
  WriteText(dir / "c.json", R"({"annotations": []})");
  ExpectError([&] { ReadCoco(dir / "c.json"); }, ErrorKind::kBadInput, {"c.json", "images"});
  WriteText(dir / "r.json", R"({"image_id": 1})");
  ExpectError([&] { ReadCocoResults(dir / "r.json"); }, ErrorKind::kBadInput,
              {"r.json", "flat JSON list"});
  WriteText(dir / "s.json", R"([{"image_id": 1, "category_id": 2, "bbox": [0, 0, 1, 1]}])");
  ExpectError([&] { ReadCocoResults(dir / "s.json"); }, ErrorKind::kBadInput, {"s.json", "score"});
}

TEST(Coco, ResultsRoundTrip) {
  TempDir dir;
  std::vector<CocoResult> results = {{1, 2, {1, 2, 3, 4}, 0.9}, {5, 6, {0.5, 0.25, 10, 20}, 0.125}};
  WriteCocoResults(dir / "r.json", results);
  const json j = ReadJsonFile(dir / "r.json");
  ASSERT_TRUE(j.is_array());
  EXPECT_EQ(j[1]["score"], 0.125);
  const auto back = ReadCocoResults(dir / "r.json");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].image_id, 5);
  EXPECT_EQ(back[1].bbox[1], 0.25);
  EXPECT_EQ(back[0].score, 0.9);
}

TEST(CocoRle, MatchesHandEncodedCountsStrings) {
  // Counts are column-major runs starting with zeros; each value is written in 5-bit groups
  // (+48), 0x20 = more groups follow, and from the 4th count on as a delta to the count two back.
  EXPECT_EQ(EncodeCocoRle(std::vector<uint8_t>(9, 0), 3, 3), "9");  // counts [9]
  // Column 0 = (0, 1, 1), rest 0: counts [1, 2, 6].
  std::vector<uint8_t> m1(9, 0);
  m1[1 * 3 + 0] = m1[2 * 3 + 0] = 1;
  EXPECT_EQ(EncodeCocoRle(m1, 3, 3), "126");
  // counts [0, 5, 3, 1]: the 4th is written as 1 - 5 = -4 -> 28 + 48 = 'L'.
  std::vector<uint8_t> m2(9, 0);
  for (int pos : {0, 1, 2, 3, 4, 8}) m2[(pos % 3) * 3 + pos / 3] = 1;
  EXPECT_EQ(EncodeCocoRle(m2, 3, 3), "053L");
  // 100 = 3 * 32 + 4: groups 4 | 0x20 = 36 -> 'T', then 3 -> '3'.
  EXPECT_EQ(EncodeCocoRle(std::vector<uint8_t>(100, 0), 10, 10), "T3");
  EXPECT_EQ(DecodeCocoRle("053L", 3, 3, "x"), m2);
  EXPECT_EQ(DecodeCocoRle("126", 3, 3, "x"), m1);
  EXPECT_EQ(DecodeCocoRle("T3", 10, 10, "x"), std::vector<uint8_t>(100, 0));
}

TEST(CocoRle, RandomMasksRoundTrip) {
  for (uint64_t trial = 0; trial < 40; ++trial) {
    Rng rng(11, trial);
    const int w = rng.Int(1, 70), h = rng.Int(1, 50);
    std::vector<uint8_t> mask(static_cast<size_t>(w) * h);
    // Blocky masks give long runs (multi-group numbers, negative deltas).
    const int x0 = rng.Int(0, w - 1), y0 = rng.Int(0, h - 1), x1 = rng.Int(x0, w - 1),
              y1 = rng.Int(y0, h - 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        mask[y * w + x] =
            ((x >= x0 && x <= x1 && y >= y0 && y <= y1) != rng.Bernoulli(0.05)) ? 1 : 0;
    const std::string counts = EncodeCocoRle(mask, w, h);
    EXPECT_EQ(DecodeCocoRle(counts, w, h, "r"), mask) << counts;
    // Painting the runs touches exactly the foreground, whatever the buffer held before.
    const auto runs = CocoRleRuns(counts, w, h, "r");
    std::vector<uint8_t> painted(mask.size(), 7);
    PaintCocoRle(runs, w, h, 255, painted.data());
    int64_t area = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
      EXPECT_EQ(painted[i], mask[i] ? 255 : 7);
      area += mask[i];
    }
    EXPECT_EQ(CocoRleArea(runs), area);
  }
}

TEST(CocoRle, MalformedCountsNameSourceAndValue) {
  ExpectError([] { DecodeCocoRle("126", 4, 4, "ann 7"); }, ErrorKind::kBadInput,
              {"ann 7", "9 pixels", "4x4"});
  ExpectError([] { DecodeCocoRle("1~", 3, 3, "ann 7"); }, ErrorKind::kBadInput, {"ann 7", "~"});
  ExpectError([] { DecodeCocoRle("T", 10, 10, "ann 7"); }, ErrorKind::kBadInput,
              {"ann 7", "ends inside"});
}

}  // namespace
}  // namespace fungraph::io
