// Robustness of every JSON reader of every tool (issue 16, classes 1 and 2; docs/conventions.md,
// "Input limits and fuzzing"): one row per input class and reader/tool. Each row corrupts one
// input of a small synthetic scene, runs the built tool and asserts the documented exit code, that
// stderr names the file and the offending value, and that the tool left no output behind.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;

// What a row does to its input file.
enum class Corruption {
  kDeep,           // JSON nested 100,000 levels (crashed every tool by stack overflow)
  kHugeNumber,     // a number that overflows a double (was "internal error", exit 1)
  kBadUtf8,        // a JSON string with an ill-formed UTF-8 byte
  kFolder,         // the file replaced by a folder
  kPlyHeaderUtf8,  // a PLY header line with an ill-formed UTF-8 byte
  kNone,           // nothing: the bad value is on the command line
};

struct Row {
  std::string name;
  std::string file;  // relative to the work folder
  Corruption how;
  // The tool and its flags; {W} is the work folder (scenes/, graphs/, answers.json, config.json,
  // detections.jsonl, ...), {O} the output that must not exist afterwards.
  std::string command;
  int exit_code;
  std::string value;  // what stderr shows besides the file name
};

int RunTool(const std::string& command, const fs::path& err) {
  const int status = std::system((command + " --log-level warn 2>" + err.string()).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size()))
    s.replace(p, from.size(), to);
  return s;
}

// The files (not folders) under `dir`, one per line: a failed run must leave none. (An empty
// output folder created before the failure tells no one that a run finished.)
std::string FilesUnder(const fs::path& dir) {
  std::string files;
  if (!fs::exists(dir)) return files;
  if (!fs::is_directory(dir)) return dir.string();
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (!e.is_directory()) files += e.path().string() + "\n";
  return files;
}

void CopyTree(const fs::path& from, const fs::path& to) {
  fs::copy(from, to, fs::copy_options::recursive);
}

std::string DeepJson(int levels) {
  std::string s;
  for (int i = 0; i < levels; ++i) s += "{\"a\":";
  return s + "1" + std::string(levels, '}');
}

void Corrupt(const fs::path& file, Corruption how) {
  switch (how) {
    case Corruption::kDeep:
      testing::WriteText(file, DeepJson(100000));
      return;
    case Corruption::kHugeNumber:
      testing::WriteText(file, "{\"a\": [0.5, 1e999]}\n");
      return;
    case Corruption::kBadUtf8:
      testing::WriteText(file, "{\"label\": \"door\xff\"}\n");
      return;
    case Corruption::kFolder:
      fs::remove(file);
      fs::create_directories(file);
      return;
    case Corruption::kPlyHeaderUtf8: {
      std::string ply = testing::ReadText(file);
      const std::string line = "property double x";
      ASSERT_NE(ply.find(line), std::string::npos);
      ply.replace(ply.find(line), line.size(), "property double x\xff");
      testing::WriteText(file, ply);
      return;
    }
    case Corruption::kNone:
      return;
  }
}

// One small synthetic scene with its graph, answers, detections and config, made once.
class RobustJson : public ::testing::TestWithParam<Row> {
 protected:
  static void SetUpTestSuite() {
    fixture_ = new testing::TempDir();
    const fs::path w = fixture_->path(), bin = testing::BinaryDir() / "bin";
    fs::copy(testing::SourceDir() / "configs/fungraph.json", w / "config.json");
    const std::string scene = (w / "scenes/900001").string();
    ok_ = RunTool(bin.string() + "/fungraph-synth --out " + (w / "scenes").string() +
                      " --preset tiny --seed 3 --frames 4 --videos 1 --size 160x120",
                  w / "err.txt") == 0 &&
          RunTool(bin.string() + "/fungraph-build --scene " + scene + " --detector oracle --out " +
                      (w / "graphs").string() + " --save-detections " +
                      (w / "detections.jsonl").string(),
                  w / "err.txt") == 0 &&
          RunTool(bin.string() + "/fungraph-query --graph " +
                      (w / "graphs/900001/graph.json").string() + " --descriptions " + scene +
                      "/900001_descriptions.json --out " + (w / "answers/900001.json").string(),
                  w / "err.txt") == 0;
    testing::WriteText(w / "coco_results.json", "[]\n");
    testing::WriteText(w / "coco.json",
                       "{\"images\": [], \"annotations\": [], \"categories\": []}\n");
    testing::WriteText(w / "names.txt", "handle\ndoor\xff\n");
    testing::WriteText(w / "model.onnx", "not a model\n");
  }
  static void TearDownTestSuite() { delete fixture_; }

  static testing::TempDir* fixture_;
  static bool ok_;
};
testing::TempDir* RobustJson::fixture_ = nullptr;
bool RobustJson::ok_ = false;

TEST_P(RobustJson, ClearErrorDocumentedCodeNoOutput) {
  ASSERT_TRUE(ok_) << "the fixture scene could not be made";
  const Row& row = GetParam();
  testing::TempDir dir;
  const fs::path w = dir / "w", out = dir / "out", err = dir / "stderr.txt";
  CopyTree(fixture_->path(), w);
  if (!row.file.empty()) Corrupt(w / row.file, row.how);
  const std::string bin = (testing::BinaryDir() / "bin").string() + "/";
  const std::string command =
      bin + Replace(Replace(row.command, "{W}", w.string()), "{O}", out.string());

  EXPECT_EQ(RunTool(command, err), row.exit_code) << command;
  const std::string message = testing::ReadText(err);
  const std::string named = row.file.empty() ? "--task" : (w / row.file).string();
  EXPECT_NE(message.find(named), std::string::npos) << "stderr does not name " << named << ":\n"
                                                    << message;
  EXPECT_NE(message.find(row.value), std::string::npos)
      << "stderr does not show '" << row.value << "':\n"
      << message;
  EXPECT_EQ(message.find("internal error"), std::string::npos) << message;
  EXPECT_EQ(FilesUnder(out), "") << "partial output left in " << out;
}

const std::string kScene = "{W}/scenes/900001";
const std::string kDeepValue = "nested deeper than 256 levels";
const std::string kHugeValue = "1e999";
const std::string kUtf8Value = "not valid JSON";

// The config: every tool, three classes.
std::vector<Row> ConfigRows() {
  const std::vector<std::pair<std::string, std::string>> tools = {
      {"synth",
       "fungraph-synth --config {W}/config.json --out {O} --preset tiny --seed 1 "
       "--frames 2 --videos 1 --size 64x48"},
      {"dataset",
       "fungraph-dataset --config {W}/config.json project --scenes {W}/scenes --out {O}"},
      {"build", "fungraph-build --config {W}/config.json --scene " + kScene +
                    " --detector oracle --out {O}"},
      {"query",
       "fungraph-query --config {W}/config.json --graph {W}/graphs/900001/graph.json "
       "--descriptions " +
           kScene + "/900001_descriptions.json --out {O}/a.json"},
      {"eval",
       "fungraph-eval --config {W}/config.json seg --scenes {W}/scenes --graphs "
       "{W}/graphs --out {O}/seg.json"},
      {"bench", "fungraph-bench --config {W}/config.json run --suite " +
                    (testing::SourceDir() / "configs/suites/regression.json").string() +
                    " --out {O}"},
  };
  std::vector<Row> rows;
  for (const auto& [tool, command] : tools) {
    rows.push_back(
        {tool + "_config_deep", "config.json", Corruption::kDeep, command, 6, kDeepValue});
    rows.push_back(
        {tool + "_config_1e999", "config.json", Corruption::kHugeNumber, command, 6, kHugeValue});
    rows.push_back({tool + "_config_folder", "config.json", Corruption::kFolder, command, 4,
                    "names a folder"});
  }
  return rows;
}

// Every other JSON input, with the tools that read it, deep / 1e999 / invalid UTF-8.
std::vector<Row> InputRows() {
  const std::string build = "fungraph-build --scene " + kScene + " --detector oracle --out {O}";
  const std::string query = "fungraph-query --graph {W}/graphs/900001/graph.json --descriptions " +
                            kScene + "/900001_descriptions.json --out {O}/a.json";
  const std::string seg =
      "fungraph-eval seg --scenes {W}/scenes --graphs {W}/graphs --out {O}/seg.json";
  const std::string export_ =
      "fungraph-eval export --graphs {W}/graphs --scenes {W}/scenes --grounding "
      "{W}/answers/900001.json --out {O}";
  const std::vector<std::tuple<std::string, std::string, std::string>> readers = {
      {"build_annotations", "scenes/900001/900001_annotations.json", build},
      {"seg_annotations", "scenes/900001/900001_annotations.json", seg},
      {"build_synthetic_gt", "scenes/900001/synthetic_gt/ground_truth.json", build},
      {"query_descriptions", "scenes/900001/900001_descriptions.json", query},
      {"export_descriptions", "scenes/900001/900001_descriptions.json", export_},
      {"query_graph", "graphs/900001/graph.json", query},
      {"seg_graph", "graphs/900001/graph.json", seg},
      {"export_graph", "graphs/900001/graph.json", export_},
      {"export_grounding", "answers/900001.json", export_},
      {"build_detections", "detections.jsonl",
       "fungraph-build --scene " + kScene +
           " --detector file --detections {W}/detections.jsonl --out {O}"},
      {"coco_gt", "coco.json",
       "fungraph-eval coco --gt {W}/coco.json --results {W}/coco_results.json --out {O}/c.json"},
      {"bench_suite", "suite.json", "fungraph-bench run --suite {W}/suite.json --out {O}"},
  };
  std::vector<Row> rows;
  for (const auto& [name, file, command] : readers) {
    const int code = name == "bench_suite" ? 6 : 3;  // a bad suite is a configuration error
    rows.push_back({name + "_deep", file, Corruption::kDeep, command, code, kDeepValue});
    rows.push_back({name + "_1e999", file, Corruption::kHugeNumber, command, code, kHugeValue});
    rows.push_back({name + "_utf8", file, Corruption::kBadUtf8, command, code, kUtf8Value});
  }
  return rows;
}

// Invalid UTF-8 in non-JSON inputs whose text reaches a JSON writer: rejected where it enters.
std::vector<Row> Utf8Rows() {
  return {
      {"seg_ply_header_utf8", "scenes/900001/900001_laser_scan.ply", Corruption::kPlyHeaderUtf8,
       "fungraph-eval seg --scenes {W}/scenes --graphs {W}/graphs --out {O}/seg.json", 3,
       "property double x\\xff"},
      {"build_class_names_utf8", "names.txt", Corruption::kNone, "", 3, "door\\xff"},
      {"query_task_utf8", "", Corruption::kNone,
       "fungraph-query --graph {W}/graphs/900001/graph.json --task 'open the door\xff' --out "
       "{O}/a.json",
       3, "open the door\\xff"},
  };
}

std::vector<Row> AllRows() {
  std::vector<Row> rows = ConfigRows();
  for (auto& r : InputRows()) rows.push_back(std::move(r));
  for (auto& r : Utf8Rows()) rows.push_back(std::move(r));
  for (Row& r : rows)
    if (r.name == "build_class_names_utf8")
      r.command = "fungraph-build --scene " + kScene +
                  " --detector dnn --model {W}/model.onnx --classes {W}/names.txt --out {O}";
  return rows;
}

INSTANTIATE_TEST_SUITE_P(Rows, RobustJson, ::testing::ValuesIn(AllRows()),
                         [](const ::testing::TestParamInfo<Row>& row_info) {
                           return row_info.param.name;
                         });

}  // namespace
}  // namespace fungraph
