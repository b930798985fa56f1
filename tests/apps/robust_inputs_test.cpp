// Robustness of the tools against bad input (issue 16, classes 3, 6 and 7), as a user meets it:
// one row per input class and reader/tool. Each row corrupts one file of a fresh copy of a tiny
// synthetic scene (or passes one bad flag), runs the built tool and asserts the documented exit
// code (docs/conventions.md), that stderr names the file and the offending value, and that no
// output was left behind.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "fungraph/io/image.h"
#include "fungraph/io/ply.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kVisit = "900001";
constexpr const char* kVideo = "90000110";

int System(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Bin(const std::string& tool) { return (testing::BinaryDir() / "bin" / tool).string(); }

// One tiny scene and its oracle graph, made once for the whole table.
class RobustInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pristine_ = new testing::TempDir();
    const fs::path root = pristine_->path();
    ASSERT_EQ(System(Bin("fungraph-synth") + " --out " + (root / "scenes").string() +
                     " --preset tiny --seed 3 --frames 8 --videos 1 --size 320x240"
                     " --log-level warn"),
              0);
    ASSERT_EQ(
        System(Bin("fungraph-build") + " --scene " + (root / "scenes" / kVisit).string() +
               " --detector oracle --out " + (root / "graphs").string() + " --log-level warn"),
        0);
  }
  static void TearDownTestSuite() {
    delete pristine_;
    pristine_ = nullptr;
  }

  void SetUp() override {
    if (!fs::exists(pristine_->path() / "graphs" / kVisit / "graph.json"))
      GTEST_SKIP() << "skipped: the fixture could not be built";
  }

 public:
  // A fresh copy of the scenes and graphs, for one row to corrupt.
  void FreshCopy() {
    for (const auto& e : fs::directory_iterator(work_.path())) fs::remove_all(e.path());
    fs::copy(pristine_->path(), work_.path(), fs::copy_options::recursive);
  }

  fs::path scenes() const { return work_.path() / "scenes"; }
  fs::path graphs() const { return work_.path() / "graphs"; }
  fs::path visit_dir() const { return scenes() / kVisit; }
  fs::path video_dir() const { return visit_dir() / kVideo; }
  fs::path scan() const { return visit_dir() / (std::string(kVisit) + "_laser_scan.ply"); }
  fs::path annotations() const { return visit_dir() / (std::string(kVisit) + "_annotations.json"); }
  fs::path descriptions() const {
    return visit_dir() / (std::string(kVisit) + "_descriptions.json");
  }
  fs::path graph_json() const { return graphs() / kVisit / "graph.json"; }
  fs::path out() const { return work_.path() / "out"; }
  fs::path first_frame() const {
    std::vector<fs::path> frames;
    for (const auto& e : fs::directory_iterator(video_dir() / "hires_wide"))
      frames.push_back(e.path());
    std::sort(frames.begin(), frames.end());
    return frames.front();
  }

  // Runs `command` (a tool and its flags), expects `code`, every string of `mentions` in its
  // output, and no file under out().
  void ExpectFails(const std::string& command, int code, const std::vector<std::string>& mentions) {
    const fs::path log = work_.path() / "log.txt";
    const int got = System(command + " > " + log.string() + " 2>&1");
    const std::string output = testing::ReadText(log);
    EXPECT_EQ(got, code) << command << "\n" << output;
    for (const auto& m : mentions)
      EXPECT_NE(output.find(m), std::string::npos) << "output does not mention '" << m << "':\n"
                                                   << output;
    if (fs::exists(out())) {
      for (const auto& e : fs::recursive_directory_iterator(out()))
        EXPECT_FALSE(e.is_regular_file()) << "partial output left: " << e.path();
    }
  }

  // The builder skips unreadable frames and lists them in build_report.json (exit 0): expects
  // that, with every string of `mentions` in the report.
  void ExpectFrameSkipped(const std::string& command, const std::vector<std::string>& mentions) {
    const fs::path log = work_.path() / "log.txt";
    EXPECT_EQ(System(command + " > " + log.string() + " 2>&1"), 0) << testing::ReadText(log);
    const fs::path report = out() / kVisit / "build_report.json";
    ASSERT_TRUE(fs::exists(report)) << testing::ReadText(log);
    const std::string text = testing::ReadText(report);
    for (const auto& m : mentions)
      EXPECT_NE(text.find(m), std::string::npos) << "report does not mention '" << m << "'";
  }

  std::string EvalSeg() const {
    return Bin("fungraph-eval") + " seg --scenes " + scenes().string() + " --graphs " +
           graphs().string() + " --out " + (out() / "seg.json").string();
  }
  std::string Build(const std::string& extra = "") const {
    return Bin("fungraph-build") + " --scene " + visit_dir().string() +
           " --detector oracle --out " + out().string() + " " + extra;
  }

  static json ReadJsonFile(const fs::path& path) {
    std::ifstream in(path);
    return json::parse(in);
  }
  static void WriteJsonFile(const fs::path& path, const json& j) {
    testing::WriteText(path, j.dump(1));
  }
  // Replaces the first `from` in the file by `to`.
  static void ReplaceInFile(const fs::path& path, const std::string& from, const std::string& to) {
    std::string text = testing::ReadText(path);
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from << " not in " << path;
    text.replace(at, from.size(), to);
    testing::WriteText(path, text);
  }

  testing::TempDir work_;

 protected:
  static testing::TempDir* pristine_;
};

testing::TempDir* RobustInputs::pristine_ = nullptr;

// The table: one row per input class and reader/tool; each row corrupts its own fresh copy.
struct Row {
  const char* name;
  std::function<void(RobustInputs&)> run;
};

const std::vector<Row>& Rows() {
  static const std::vector<Row> rows = {
      // class 3: hangs and unbounded resources
      {"EvalRejectsAScanHeaderPromisingFourBillionVertices",
       [](RobustInputs& t) {
         t.ReplaceInFile(t.scan(), "element vertex ", "element vertex 4000000000\ncomment was ");
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "truncated", "4000000000"});
       }},
      {"EvalRejectsATruncatedScan",
       [](RobustInputs& t) {
         const auto size = fs::file_size(t.scan());
         fs::resize_file(t.scan(), size / 2);
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "truncated"});
       }},
      {"EvalRejectsANonFiniteScanVertex",
       [](RobustInputs& t) {
         PointCloud cloud = io::ReadPly(t.scan());
         cloud.positions[17].z() = std::numeric_limits<double>::quiet_NaN();
         io::WritePly(t.scan(), cloud);
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "vertex 17", "nan"});
       }},
      {"EvalRejectsAHeaderOnlyScan",
       [](RobustInputs& t) {
         io::WritePly(t.scan(), PointCloud{});
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "no vertices"});
       }},
      {"OptionsWithoutSaneRangeAreRefused",
       [](RobustInputs& t) {
         t.ExpectFails(t.Build("--set oracle.false_positives_per_frame=1e9"), 6,
                       {"oracle.false_positives_per_frame", "[0, 1000]", "1000000000"});
         t.ExpectFails(Bin("fungraph-dataset") + " slice --coco x.json --images " +
                           t.scenes().string() + " --out " + t.out().string() +
                           " --set slicing.slice_width_px=1",
                       6, {"slicing.slice_width_px", "[16, 8192]", "(got 1)"});
         t.ExpectFails(Bin("fungraph-dataset") + " slice --coco x.json --images " +
                           t.scenes().string() + " --out " + t.out().string() + " --size 1",
                       2, {"--size", "'1'", "[16, 8192]"});
       }},
      // class 6: bad input accepted silently
      {"GraphWithExcludeAffordanceIsBadInput",
       [](RobustInputs& t) {
         json g = t.ReadJsonFile(t.graph_json());
         for (auto& n : g["nodes"])
           if (n["kind"] == "element") {
             n["affordance"] = "exclude";
             break;
           }
         t.WriteJsonFile(t.graph_json(), g);
         t.ExpectFails(t.EvalSeg(), 3,
                       {t.graph_json().string(), "exclude", "not an affordance class"});
       }},
      {"GraphWithUnknownRelationOrWrongNodeKindsIsBadInput",
       [](RobustInputs& t) {
         json g = t.ReadJsonFile(t.graph_json());
         ASSERT_FALSE(g["links"].empty());
         json original = g;
         g["links"][0]["relation"] = "touches";
         t.WriteJsonFile(t.graph_json(), g);
         t.ExpectFails(t.EvalSeg(), 3, {t.graph_json().string(), "unknown relation", "touches"});
         // A has_part link between two objects.
         std::vector<std::string> objects;
         for (const auto& n : original["nodes"])
           if (n["kind"] == "object") objects.push_back(n["id"]);
         ASSERT_GE(objects.size(), 2u);
         original["links"].push_back({{"source", objects[0]},
                                      {"target", objects[1]},
                                      {"relation", "has_part"},
                                      {"affordance", nullptr},
                                      {"confidence", 1.0}});
         t.WriteJsonFile(t.graph_json(), original);
         t.ExpectFails(t.EvalSeg(), 3, {t.graph_json().string(), "has_part", objects[1]});
       }},
      {"DuplicateAnnotIdIsBadInput",
       [](RobustInputs& t) {
         json a = t.ReadJsonFile(t.annotations());
         ASSERT_GE(a["annotations"].size(), 2u);
         const std::string id = a["annotations"][0]["annot_id"];
         a["annotations"][1]["annot_id"] = id;
         t.WriteJsonFile(t.annotations(), a);
         t.ExpectFails(t.EvalSeg(), 3, {t.annotations().string(), "duplicate annot_id", id});
         t.ExpectFails(t.Build(), 3, {t.annotations().string(), "duplicate annot_id", id});
       }},
      {"DuplicateDescIdIsBadInput",
       [](RobustInputs& t) {
         json d = t.ReadJsonFile(t.descriptions());
         ASSERT_GE(d["descriptions"].size(), 2u);
         const std::string id = d["descriptions"][0]["desc_id"];
         d["descriptions"][1]["desc_id"] = id;
         t.WriteJsonFile(t.descriptions(), d);
         fs::create_directories(t.work_.path() / "pred");
         t.ExpectFails(Bin("fungraph-eval") + " queries --scenes " + t.scenes().string() +
                           " --pred " + (t.work_.path() / "pred").string() + " --out " +
                           (t.out() / "q.json").string(),
                       3, {t.descriptions().string(), "duplicate desc_id", id});
       }},
      {"VisitIdDisagreeingWithItsFolderIsRefusedByBuildAndEval",
       [](RobustInputs& t) {
         json a = t.ReadJsonFile(t.annotations());
         a["visit_id"] = 123456;
         t.WriteJsonFile(t.annotations(), a);
         t.ExpectFails(t.EvalSeg(), 3, {t.annotations().string(), "visit_id 123456"});
         t.ExpectFails(t.Build(), 3, {t.annotations().string(), "visit_id 123456"});
       }},
      {"NanOrOutOfRangeThresholdFlagsAreUsageErrors",
       [](RobustInputs& t) {
         fs::create_directories(t.work_.path() / "pred");
         t.ExpectFails(Bin("fungraph-eval") + " queries --scenes " + t.scenes().string() +
                           " --pred " + (t.work_.path() / "pred").string() + " --out " +
                           (t.out() / "q.json").string() + " --success-iou nan",
                       2, {"--success-iou", "'nan'", "[0, 1]"});
         t.ExpectFails(Bin("fungraph-eval") + " links --scenes " + t.scenes().string() +
                           " --graphs " + t.graphs().string() + " --out " +
                           (t.out() / "l.json").string() + " --min-element-iou 2",
                       2, {"--min-element-iou", "'2'", "[0, 1]"});
         t.ExpectFails(t.Build("--max-frames -1"), 2, {"--max-frames", "'-1'"});
         t.ExpectFails(t.Build("--render -1"), 2, {"--render", "'-1'"});
         t.ExpectFails(t.Build("--threads -3"), 2, {"--threads", "'-3'"});
       }},
      // Knobs that were flags only are declared options: recorded in config_used.json, settable by
      // --set (a flag given wins), validated with the option's name.
      {"FrameSelectionIsTheDeclaredBuildGroup",
       [](RobustInputs& t) {
         const json pristine = t.ReadJsonFile(t.graphs() / kVisit / "config_used.json");
         EXPECT_EQ(pristine["options"]["build"], (json{{"frame_stride", 1}, {"max_frames", 0}}));
         const fs::path built = t.work_.path() / "built";
         ASSERT_EQ(System(Bin("fungraph-build") + " --scene " + t.visit_dir().string() +
                          " --detector oracle --out " + built.string() +
                          " --set build.frame_stride=3 --frame-stride 2 --max-frames 3"
                          " --log-level warn"),
                   0);
         const json used = t.ReadJsonFile(built / kVisit / "config_used.json");
         EXPECT_EQ(used["options"]["build"], (json{{"frame_stride", 2}, {"max_frames", 3}}));
         EXPECT_EQ(t.ReadJsonFile(built / kVisit / "build_report.json")["frames"]["used"], 3);
         t.ExpectFails(t.Build("--set build.frame_stride=0"), 6,
                       {"build.frame_stride: must be in [1, 100000] (got 0)"});
         t.ExpectFails(t.Build("--set build.max_frames=-1"), 6,
                       {"build.max_frames: must be in [0, 1e+07] (got -1)"});
         t.ExpectFails(t.Build("--set build.frame_stride=two"), 2, {"build.frame_stride", "two"});
       }},
      {"EvalThresholdsAreDeclaredOptionGroups",
       [](RobustInputs& t) {
         fs::create_directories(t.work_.path() / "pred");
         const std::string queries =
             Bin("fungraph-eval") + " queries --scenes " + t.scenes().string() + " --pred " +
             (t.work_.path() / "pred").string() + " --out " + (t.out() / "q.json").string();
         t.ExpectFails(queries + " --set grounding_success.success_iou=1.5", 6,
                       {"grounding_success.success_iou: must be in [0, 1] (got 1.5)"});
         const std::string links = Bin("fungraph-eval") + " links --scenes " + t.scenes().string() +
                                   " --graphs " + t.graphs().string();
         t.ExpectFails(links + " --out " + (t.out() / "l.json").string() +
                           " --set parent_links.min_object_share=-0.5",
                       6, {"parent_links.min_object_share: must be in [0, 1] (got -0.5)"});
         // Each subcommand loads its own groups only.
         t.ExpectFails(t.EvalSeg() + " --set parent_links.min_element_iou=0.3", 2,
                       {"parent_links", "does not use"});
         const fs::path result = t.work_.path() / "links" / "l.json";
         ASSERT_EQ(System(links + " --out " + result.string() +
                          " --set parent_links.min_element_iou=0.5 --min-element-iou 0.3"
                          " --log-level warn"),
                   0);
         const json used = t.ReadJsonFile(t.work_.path() / "links" / "l.config_used.json");
         EXPECT_EQ(used["options"]["parent_links"],
                   (json{{"min_element_iou", 0.3}, {"min_object_share", 0.5}}));
         EXPECT_EQ(t.ReadJsonFile(result)["options"]["min_element_iou"], 0.3);
       }},
      {"MinAboveMaxIsAConfigError",
       [](RobustInputs& t) {
         t.ExpectFails(t.Build("--set oracle.score_min=0.9 --set oracle.score_max=0.1"), 6,
                       {"oracle.score_min (0.9) must be <= oracle.score_max (0.1)"});
       }},
      {"UnparsableSetValueIsAUsageError",
       [](RobustInputs& t) {
         t.ExpectFails(t.Build("--set oracle.seed=abc"), 2, {"oracle.seed", "abc"});
       }},
      {"EmptyOrAbsurdTrajectoryIsBadInput",
       [](RobustInputs& t) {
         const fs::path traj = t.video_dir() / "hires_poses.traj";
         const std::string original = testing::ReadText(traj);
         testing::WriteText(traj, "");
         t.ExpectFails(t.Build(), 3, {traj.string(), "no pose rows"});
         testing::WriteText(traj, original);
         std::string text = original;
         text.replace(text.find('\n') - 4, 4, "1e300");  // the first row's tz, in metres
         testing::WriteText(traj, text);
         t.ExpectFails(t.Build(), 3, {traj.string() + ":1", "1e300"});
       }},
      // The builder's policy for an unreadable frame is to skip it and list it in the report.
      {"FrameOfTheWrongSizeIsRefusedNamingBothFiles",
       [](RobustInputs& t) {
         const fs::path frame = t.first_frame();
         io::WriteColorImage(frame, cv::Mat(100, 200, CV_8UC3, cv::Scalar(10, 20, 30)));
         t.ExpectFrameSkipped(t.Build(), {frame.filename().string(), "image 200x100",
                                          "intrinsics 320x240", ".pincam"});
       }},
      {"TruncatedJpegIsRefused",
       [](RobustInputs& t) {
         const fs::path frame = t.first_frame();
         fs::resize_file(frame, fs::file_size(frame) * 2 / 3);
         t.ExpectFrameSkipped(t.Build(), {frame.filename().string(), "truncated"});
       }},
      {"AbsurdCoordinatesAreBadInput",
       [](RobustInputs& t) {
         PointCloud cloud = io::ReadPly(t.scan());
         cloud.positions[3].x() = 1e300;
         io::WritePly(t.scan(), cloud);
         t.ExpectFails(t.Build(), 3, {t.scan().string(), "vertex 3", "1e+300"});
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "vertex 3", "1e+300"});
       }},
      {"UnknownPlyVersionIsBadInput",
       [](RobustInputs& t) {
         t.ReplaceInFile(t.scan(), "binary_little_endian 1.0", "binary_little_endian 2.0");
         t.ExpectFails(t.EvalSeg(), 3, {t.scan().string(), "version", "2.0"});
         t.ExpectFails(t.Build(), 3, {t.scan().string(), "version", "2.0"});
       }},
      // class 7: wrong exit codes and unclear messages
      {"MissingInputsAreExitFour",
       [](RobustInputs& t) {
         fs::remove(t.graph_json());
         t.ExpectFails(t.EvalSeg(), 4, {t.graph_json().string()});
         fs::remove(t.annotations());
         t.ExpectFails(t.EvalSeg() + " --visits " + kVisit, 4, {t.annotations().string()});
         t.ExpectFails(Bin("fungraph-dataset") + " slice --coco " + t.descriptions().string() +
                           " --images " + (t.work_.path() / "no-images").string() + " --out " +
                           t.out().string(),
                       4, {(t.work_.path() / "no-images").string(), "--images"});
       }},
      {"AffordanceListsInErrorsDoNotOfferExclude",
       [](RobustInputs& t) {
         json g = t.ReadJsonFile(t.graph_json());
         for (auto& n : g["nodes"])
           if (n["kind"] == "element") {
             n["affordance"] = "hook_push";
             break;
           }
         t.WriteJsonFile(t.graph_json(), g);
         const fs::path log = t.work_.path() / "log.txt";
         EXPECT_EQ(System(t.EvalSeg() + " > " + log.string() + " 2>&1"), 3);
         const std::string output = testing::ReadText(log);
         EXPECT_NE(output.find("hook_push"), std::string::npos) << output;
         EXPECT_NE(output.find("unplug"), std::string::npos) << output;
         EXPECT_EQ(output.find("exclude"), std::string::npos) << output;
       }},
  };
  return rows;
}

TEST_F(RobustInputs, EveryRowFailsCleanlyWithTheDocumentedCode) {
  for (const Row& row : Rows()) {
    SCOPED_TRACE(row.name);
    FreshCopy();
    row.run(*this);
  }
}

}  // namespace
}  // namespace fungraph
