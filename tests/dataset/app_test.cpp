// fungraph-dataset command line: outputs and the documented exit codes (docs/cli/dataset.md).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"
#include "fungraph/synth/generate.h"
#include "support/test_support.h"

namespace fungraph {
namespace {
namespace fs = std::filesystem;

fs::path App() { return testing::BinaryDir() / "bin" / "fungraph-dataset"; }

// Runs the app with `args`, stderr to `log`; returns its exit code.
int RunApp(const std::string& args, const fs::path& log) {
  const std::string cmd = App().string() + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

#define REQUIRE_APP()                                                                \
  do {                                                                               \
    if (!fs::exists(App())) GTEST_SKIP() << "fungraph-dataset not built: " << App(); \
  } while (0)

TEST(DatasetApp, SlicesSahisFixtureWithItsSettings) {
  REQUIRE_APP();
  const auto dir = testing::SharedDataDir("sahi-terrain1");
  FUNGRAPH_REQUIRE_SHARED(dir, "SAHI terrain1 fixture");
  testing::TempDir tmp;
  const fs::path out = tmp / "out";
  const std::string args = "slice --coco " + (dir / "terrain1_coco.json").string() + " --images " +
                           dir.string() + " --out " + out.string() +
                           " --size 512 --overlap-height 0.1 --overlap-width 0.4 "
                           "--min-area-ratio 0.1 --yolo --log-level warn";
  ASSERT_EQ(RunApp(args, tmp / "log"), 0) << testing::ReadText(tmp / "log");
  const auto coco = io::ReadCoco(out / "sliced_coco.json");
  ASSERT_EQ(coco.images.size(), 18u);
  ASSERT_EQ(coco.annotations.size(), 14u);
  EXPECT_EQ(coco.annotations[2].image_id, 14);
  const cv::Mat s3 = cv::imread((out / "images" / coco.images[3].file_name).string());
  EXPECT_EQ(s3.cols, 512);
  EXPECT_EQ(s3.rows, 512);
  EXPECT_TRUE(fs::exists(out / "labels" / "terrain1_0_308_853_820_1365.txt"));
  EXPECT_TRUE(fs::exists(out / "data.yaml"));
  const auto used = io::ReadJsonFile(out / "config_used.json");
  EXPECT_EQ(used["options"]["slicing"]["slice_width_px"], 512);
  EXPECT_DOUBLE_EQ(used["options"]["slicing"]["overlap_width_ratio"].get<double>(), 0.4);
  // A second run into the same folder needs --overwrite.
  EXPECT_EQ(RunApp(args, tmp / "log2"), 5) << testing::ReadText(tmp / "log2");
  EXPECT_EQ(RunApp(args + " --overwrite", tmp / "log3"), 0);
}

TEST(DatasetApp, ProjectsASyntheticSceneAndMapsErrorsToExitCodes) {
  REQUIRE_APP();
  testing::TempDir tmp;
  synth::SynthOptions o;
  o.visit_id = "900011";
  o.size = "640x480";
  o.frames = 8;
  o.lowres = false;
  synth::GenerateScene(o, tmp / "scenes");
  const std::string base = "project --scenes " + (tmp / "scenes").string() + " --log-level warn";
  const fs::path out = tmp / "out";
  ASSERT_EQ(RunApp(base + " --out " + out.string() +
                       " --set projection.min_box_area_px2=30 --set dataset.val_fraction=0",
                   tmp / "log"),
            0)
      << testing::ReadText(tmp / "log");
  EXPECT_TRUE(fs::exists(out / "scenes" / "900011.json"));
  EXPECT_TRUE(fs::exists(out / "annotations" / "instances_train.json"));
  EXPECT_TRUE(fs::exists(out / "data.yaml"));
  EXPECT_TRUE(fs::exists(out / "stats.md"));
  const auto used = io::ReadJsonFile(out / "config_used.json");
  EXPECT_EQ(used["options"]["projection"]["min_box_area_px2"], 30);
  // The threshold applied is reported per frame size: the absolute 30 px^2 as set.
  const auto stats = io::ReadJsonFile(out / "stats.json");
  EXPECT_EQ(stats["total"]["min_box_area_px2_by_frame_size"], (nlohmann::json{{"640x480", 30.0}}));
  EXPECT_THAT(testing::ReadText(out / "stats.md"), ::testing::HasSubstr("640x480 frames 30.00"));
  // Resuming the same folder works; merge alone works.
  EXPECT_EQ(RunApp(base + " --out " + out.string() +
                       " --set projection.min_box_area_px2=30 "
                       "--set dataset.val_fraction=0",
                   tmp / "log"),
            0);
  EXPECT_EQ(RunApp("merge --out " + out.string() + " --set dataset.val_fraction=0", tmp / "log"), 0)
      << testing::ReadText(tmp / "log");

  // Without a setting, theta_area follows the frame size: 800 * (640 * 480) / (1920 * 1440).
  const fs::path scaled = tmp / "scaled";
  ASSERT_EQ(
      RunApp(base + " --out " + scaled.string() + " --set dataset.val_fraction=0", tmp / "log"), 0)
      << testing::ReadText(tmp / "log");
  const auto scaled_used = io::ReadJsonFile(scaled / "config_used.json");
  EXPECT_EQ(scaled_used["options"]["projection"]["min_box_area_px2"], -1);
  EXPECT_EQ(scaled_used["options"]["projection"]["min_box_area_px2_at_1920x1440"], 800);
  const auto scaled_stats = io::ReadJsonFile(scaled / "stats.json");
  EXPECT_DOUBLE_EQ(scaled_stats["total"]["min_box_area_px2_by_frame_size"]["640x480"].get<double>(),
                   800.0 * 640 * 480 / (1920 * 1440));
  EXPECT_THAT(testing::ReadText(scaled / "stats.md"), ::testing::HasSubstr("640x480 frames 88.89"));

  EXPECT_EQ(RunApp(base + " --out " + (tmp / "o2").string() + " --shard x", tmp / "log"), 2);
  EXPECT_THAT(testing::ReadText(tmp / "log"), ::testing::HasSubstr("--shard"));
  EXPECT_EQ(
      RunApp(base + " --out " + (tmp / "o2").string() + " --set projection.nope=1", tmp / "log"),
      2);
  EXPECT_THAT(testing::ReadText(tmp / "log"), ::testing::HasSubstr("projection.nope"));
  EXPECT_EQ(
      RunApp(base + " --out " + (tmp / "o2").string() + " --set projection.min_visible_fraction=2",
             tmp / "log"),
      6);
  EXPECT_THAT(testing::ReadText(tmp / "log"), ::testing::HasSubstr("min_visible_fraction"));
  EXPECT_EQ(
      RunApp(base + " --out " + (tmp / "o2").string() + " --set dataset.classes=rotate,exclude",
             tmp / "log"),
      6);
  EXPECT_EQ(
      RunApp("project --scenes " + (tmp / "missing").string() + " --out " + (tmp / "o3").string(),
             tmp / "log"),
      4);
  EXPECT_THAT(testing::ReadText(tmp / "log"), ::testing::HasSubstr("missing"));
  EXPECT_EQ(RunApp("merge --out " + (tmp / "o4").string(), tmp / "log"), 4);
  // A non-empty folder that is not ours is refused.
  testing::WriteText(tmp / "foreign" / "x.txt", "x");
  EXPECT_EQ(RunApp(base + " --out " + (tmp / "foreign").string(), tmp / "log"), 5);
  EXPECT_EQ(RunApp("frobnicate", tmp / "log"), 2);
}

}  // namespace
}  // namespace fungraph
