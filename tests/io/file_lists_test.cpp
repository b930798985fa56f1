#include "fungraph/io/file_lists.h"

#include <gtest/gtest.h>

#include <set>

#include "io_test_util.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {
using fungraph::testing::ExpectError;
using fungraph::testing::TempDir;
using fungraph::testing::WriteText;

TEST(FileLists, ParsesHandWrittenListsAndReportsBadLines) {
  TempDir dir;
  WriteText(dir / "s.txt", "420673\n\n421002\r\n");
  EXPECT_EQ(ReadSceneList(dir / "s.txt"), (std::vector<std::string>{"420673", "421002"}));
  WriteText(dir / "bad.txt", "420673\n4210x2\n");
  ExpectError([&] { ReadSceneList(dir / "bad.txt"); }, ErrorKind::kBadInput,
              {"bad.txt:2", "4210x2"});
  WriteText(dir / "v.csv", "visit_id,video_id\n1,10\n2,20\n");
  EXPECT_EQ(ReadVisitVideoList(dir / "v.csv"), (std::vector<VisitVideo>{{"1", "10"}, {"2", "20"}}));
  WriteText(dir / "w.csv", "visit_id,video_id\n1,10,5\n");
  ExpectError([&] { ReadVisitVideoList(dir / "w.csv"); }, ErrorKind::kBadInput,
              {"w.csv:2", "found 3"});
  WriteText(dir / "x.csv", "visit,video\n1,10\n");
  ExpectError([&] { ReadVisitVideoList(dir / "x.csv"); }, ErrorKind::kBadInput,
              {"x.csv", "visit_id"});
  ExpectError([&] { ReadSceneList(dir / "none.txt"); }, ErrorKind::kMissingInput, {"none.txt"});
  EXPECT_EQ(ParseSkyDirection("left"), SkyDirection::kLeft);
  EXPECT_EQ(ParseSkyDirection("NA"), SkyDirection::kUnknown);
  EXPECT_EQ(SkyDirectionName(SkyDirection::kDown), "Down");
}

TEST(FileLists, OfficialSplitsAndMetadata) {
  const auto dir = fungraph::testing::SharedDataDir("scenefun3d-file-lists");
  FUNGRAPH_REQUIRE_SHARED(dir, "scenefun3d-file-lists");
  const auto train = ReadSceneList(dir / "train_scenes.txt");
  const auto val = ReadSceneList(dir / "val_scenes.txt");
  const auto test = ReadSceneList(dir / "test_scenes.txt");
  EXPECT_EQ(train.size(), 200u);
  EXPECT_EQ(val.size(), 30u);
  EXPECT_EQ(test.size(), 85u);
  EXPECT_EQ(train.front(), "420673");
  std::set<std::string> all(train.begin(), train.end());
  all.insert(val.begin(), val.end());
  all.insert(test.begin(), test.end());
  EXPECT_EQ(all.size(), 315u);  // the splits are disjoint
  const auto videos = ReadVisitVideoList(dir / "train_val_set.csv");
  EXPECT_EQ(videos.size(), 609u);
  EXPECT_EQ(videos.front(), (VisitVideo{"420673", "42445198"}));
  EXPECT_EQ(ReadVisitVideoList(dir / "train_val_set_only_one_video.csv").size(), 230u);
  EXPECT_EQ(ReadVisitVideoList(dir / "test_set.csv").size(), 220u);
  EXPECT_EQ(ReadVisitVideoList(dir / "test_set_only_one_video.csv").size(), 85u);
  const auto meta = ReadArkitMetadata(dir / "arkitscenes" / "metadata.csv");
  EXPECT_EQ(meta.size(), 5071u);
  EXPECT_EQ(meta.front().video_id, "40753679");
  EXPECT_FALSE(meta.front().visit_id.has_value());  // "NA"
  EXPECT_EQ(meta.front().fold, "Training");
  size_t left = 0;
  for (const auto& m : meta) left += m.sky_direction == SkyDirection::kLeft;
  EXPECT_EQ(left, 2334u);
}

}  // namespace
}  // namespace fungraph::io
