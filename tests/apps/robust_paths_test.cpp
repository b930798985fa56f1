// The output guarantees of docs/conventions.md ("Guarantees"), through the built executables:
// ids and names from inputs never make a tool write (or read) outside the folders it was given,
// a failed command leaves no partial output, output-folder problems exit 5 with the path named,
// and two runs writing one --out cannot both succeed. Table-driven: one row per failure class and
// tool; each row checks the exit code, that stderr names the file and the value, that no partial
// output remains and that nothing appeared outside --out.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct ToolResult {
  int code = -1;
  std::string err;
};

fs::path Bin(const std::string& tool) { return testing::BinaryDir() / "bin" / tool; }

ToolResult RunTool(const std::string& args, const fs::path& err_file) {
  const std::string cmd = args + " --log-level warn 2> '" + err_file.string() + "' > /dev/null";
  const int status = std::system(cmd.c_str());
  ToolResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = fs::exists(err_file) ? testing::ReadText(err_file) : "";
  return r;
}

json ReadJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

void WriteJson(const fs::path& p, const json& j) { testing::WriteText(p, j.dump(1)); }

// Every path under `dir` (relative), to prove that a failed command added nothing.
std::set<std::string> Listing(const fs::path& dir) {
  std::set<std::string> out;
  if (!fs::exists(dir)) return out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it)
    out.insert(it->path().lexically_relative(dir).string());  // no stat: links may loop
  return out;
}

// One scene, its graph and its answers, made once for every test here (about 10 s).
class RobustPaths : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fixture_ = new testing::TempDir();
    const fs::path d = fixture_->path();
    const fs::path err = d / "setup.err";
    ASSERT_EQ(RunTool(Bin("fungraph-synth").string() + " --out " + (d / "scenes").string() +
                          " --preset tiny --seed 3 --frames 12 --videos 1 --size 320x240",
                      err)
                  .code,
              0)
        << testing::ReadText(err);
    ASSERT_EQ(
        RunTool(Bin("fungraph-build").string() + " --scene " + (d / "scenes/900001").string() +
                    " --detector oracle --out " + (d / "graphs").string(),
                err)
            .code,
        0)
        << testing::ReadText(err);
    ASSERT_EQ(RunTool(Bin("fungraph-query").string() + " --graph " +
                          (d / "graphs/900001/graph.json").string() + " --descriptions " +
                          (d / "scenes/900001/900001_descriptions.json").string() + " --out " +
                          (d / "answers/900001.json").string(),
                      err)
                  .code,
              0)
        << testing::ReadText(err);
    ASSERT_EQ(
        RunTool(Bin("fungraph-eval").string() + " export --graphs " + (d / "graphs").string() +
                    " --scenes " + (d / "scenes").string() + " --grounding " +
                    (d / "answers/900001.json").string() + " --out " + (d / "submission").string(),
                err)
            .code,
        0)
        << testing::ReadText(err);
    // A two-image COCO set for the slicer.
    fs::create_directories(d / "images");
    const fs::path frames = d / "scenes/900001";
    json coco = {{"images", json::array()},
                 {"annotations", json::array()},
                 {"categories", {{{"id", 1}, {"name", "rotate"}}}}};
    int id = 1;
    for (const auto& e : fs::recursive_directory_iterator(frames)) {
      if (e.path().extension() != ".jpg" || id > 2) continue;
      fs::copy_file(e.path(), d / "images" / ("im" + std::to_string(id) + ".jpg"));
      coco["images"].push_back({{"id", id},
                                {"file_name", "im" + std::to_string(id) + ".jpg"},
                                {"width", 320},
                                {"height", 240}});
      ++id;
    }
    WriteJson(d / "coco.json", coco);
  }
  static void TearDownTestSuite() {
    delete fixture_;
    fixture_ = nullptr;
  }

  static fs::path Fixture() { return fixture_->path(); }
  static std::string Scenes() { return (Fixture() / "scenes").string(); }
  static std::string Graphs() { return (Fixture() / "graphs").string(); }

  testing::TempDir work_;
  static testing::TempDir* fixture_;
};
testing::TempDir* RobustPaths::fixture_ = nullptr;

// One row: a command (with {W} for the row's work folder) that must fail.
struct Row {
  std::string name;
  std::function<void(const fs::path& work)> prepare;  // writes the bad input into work
  std::string command;                                // {W} = work folder
  int exit_code;
  std::vector<std::string> stderr_names;  // the file and the value, as printed
  std::string out;                        // the --out under work that must not exist afterwards
};

std::string Expand(std::string s, const fs::path& work) {
  for (size_t at; (at = s.find("{W}")) != std::string::npos;) s.replace(at, 3, work.string());
  return s;
}

void CheckRow(const Row& row, const fs::path& work) {
  SCOPED_TRACE(row.name);
  if (row.prepare) row.prepare(work);
  const auto before = Listing(work.parent_path());
  const auto r = RunTool(Expand(row.command, work), work.parent_path() / (row.name + ".err"));
  EXPECT_EQ(r.code, row.exit_code) << r.err;
  for (const auto& n : row.stderr_names)
    EXPECT_NE(r.err.find(Expand(n, work)), std::string::npos)
        << "stderr should name " << Expand(n, work) << ":\n"
        << r.err;
  if (!row.out.empty()) {
    const fs::path out = Expand(row.out, work);
    EXPECT_TRUE(!fs::exists(out) || fs::is_regular_file(out) || fs::is_empty(out))
        << "partial output left in " << out;
  }
  // Nothing new beside the work folder, and nothing left by the tool but its stderr: no "../"
  // write, no staging folder, no lock file.
  auto after = Listing(work.parent_path());
  after.erase(row.name + ".err");
  for (const auto& p : after) {
    if (before.count(p)) continue;
    EXPECT_EQ(p.rfind(work.filename().string() + "/", 0), 0u) << "written outside: " << p;
    for (const char* bad : {"evil", "partial", "fungraph-lock"})
      EXPECT_EQ(p.find(bad), std::string::npos) << "left behind: " << p;
  }
}

TEST_F(RobustPaths, IdsThatBecomePathsAreRefused) {
  const fs::path answers = Fixture() / "answers/900001.json";
  const std::string export_cmd = Bin("fungraph-eval").string() + " export --graphs " + Graphs() +
                                 " --scenes " + Scenes() + " --out {W}/sub";
  const std::vector<Row> rows = {
      {"export_grounding_desc_id",
       [&](const fs::path& w) {
         json a = ReadJson(answers);
         a["answers"][0]["desc_id"] = "../../evil";
         WriteJson(w / "answers.json", a);
       },
       export_cmd + " --grounding {W}/answers.json",
       3,
       {"{W}/answers.json", "desc_id", "'../../evil'"},
       "{W}/sub"},
      {"export_plain_json_visit",
       [&](const fs::path& w) {
         WriteJson(w / "g.json", {{"../../evil", {{"d1", {"F1"}}}}});
       },
       export_cmd + " --grounding {W}/g.json",
       3,
       {"{W}/g.json", "'../../evil'"},
       "{W}/sub"},
      {"export_descriptions_desc_id",
       [&](const fs::path& w) {
         fs::copy(Fixture() / "scenes", w / "scenes", fs::copy_options::recursive);
         const fs::path desc = w / "scenes/900001/900001_descriptions.json";
         json d = ReadJson(desc);
         // Release layout: {"visit_id", "descriptions": [...]} or a list of such visits.
         json& list = d.is_array() ? d[0]["descriptions"] : d["descriptions"];
         list.push_back(list[0]);
         list.back()["desc_id"] = "../evil";
         WriteJson(desc, d);
       },
       Bin("fungraph-eval").string() + " export --graphs " + Graphs() +
           " --scenes {W}/scenes --grounding " + answers.string() + " --out {W}/sub",
       3,
       {"{W}/scenes/900001/900001_descriptions.json", "'../evil'"},
       "{W}/sub"},
      {"slice_name",
       nullptr,
       Bin("fungraph-dataset").string() + " slice --coco " + (Fixture() / "coco.json").string() +
           " --images " + (Fixture() / "images").string() + " --out {W}/sl --name ../evil",
       3,
       {"--name", "'../evil'"},
       "{W}/sl"},
      {"build_scene_id",
       nullptr,
       Bin("fungraph-build").string() + " --scene " + Scenes() +
           "/900001 --detector oracle --scene-id ../evil --out {W}/g",
       2,  // a command-line value: graph::OpenBuildInput refuses it as usage
       {"scene id", "'../evil'"},
       "{W}/g"},
      {"dataset_visits",
       nullptr,
       Bin("fungraph-dataset").string() + " project --scenes " + Scenes() +
           " --visits ../evil --out {W}/ds",
       3,
       {"--visits", "'../evil'"},
       "{W}/ds"},
  };
  for (const auto& row : rows) {
    const fs::path w = work_ / row.name;
    fs::create_directories(w);
    CheckRow(row, w);
  }
}

TEST_F(RobustPaths, SlicerReadsOnlyInsideImages) {
  const std::string slice = Bin("fungraph-dataset").string() + " slice --images " +
                            (Fixture() / "images").string() + " --out {W}/sl --coco {W}/c.json";
  const auto with_file_name = [&](const std::string& name) {
    return [=](const fs::path& w) {
      json c = ReadJson(Fixture() / "coco.json");
      c["images"][1]["file_name"] = name;
      WriteJson(w / "c.json", c);
    };
  };
  const std::string abs = (Fixture() / "images/im1.jpg").string();
  const std::vector<Row> rows = {
      {"absolute",
       with_file_name(abs),
       slice,
       3,
       {"{W}/c.json", "file_name", "'" + abs + "'"},
       "{W}/sl"},
      {"dotdot",
       with_file_name("../images/im1.jpg"),
       slice,
       3,
       {"{W}/c.json", "'../images/im1.jpg'"},
       "{W}/sl"},
  };
  for (const auto& row : rows) {
    const fs::path w = work_ / row.name;
    fs::create_directories(w);
    CheckRow(row, w);
  }
}

// A command that fails half-way leaves nothing, or the previous complete output.
TEST_F(RobustPaths, FailedCommandsLeaveNoPartialOutput) {
  const fs::path answers = Fixture() / "answers/900001.json";
  // The second answer names a node the graph lacks: the export fails after writing files.
  const auto bad_node = [&](const fs::path& w) {
    json a = ReadJson(answers);
    a["answers"][1]["node_ids"] = {"F99999"};
    a["answers"][1]["element_ids"] = {"F99999"};
    WriteJson(w / "answers.json", a);
  };
  const std::string export_cmd = Bin("fungraph-eval").string() + " export --graphs " + Graphs() +
                                 " --scenes " + Scenes() + " --grounding {W}/answers.json";
  const std::vector<Row> rows = {
      {"export_half_way",
       bad_node,
       export_cmd + " --out {W}/sub",
       3,
       {"{W}/answers.json", "F99999"},
       "{W}/sub"},
      {"dataset_missing_visit",
       nullptr,
       Bin("fungraph-dataset").string() + " project --scenes " + Scenes() +
           " --visits 900001,123456 --out {W}/ds",
       4,
       {"123456"},
       "{W}/ds"},
  };
  for (const auto& row : rows) {
    const fs::path w = work_ / row.name;
    fs::create_directories(w);
    CheckRow(row, w);
  }
  // --overwrite that fails keeps the previous complete submission, byte for byte.
  const fs::path w = work_ / "export_overwrite";
  fs::create_directories(w);
  const fs::path err = work_ / "ok.err";
  ASSERT_EQ(
      RunTool(Bin("fungraph-eval").string() + " export --graphs " + Graphs() + " --scenes " +
                  Scenes() + " --grounding " + answers.string() + " --out " + (w / "sub").string(),
              err)
          .code,
      0)
      << testing::ReadText(err);
  const auto complete = Listing(w / "sub");
  ASSERT_FALSE(complete.empty());
  bad_node(w);
  const auto r =
      RunTool(Expand(export_cmd, w) + " --out " + (w / "sub").string() + " --overwrite", err);
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_EQ(Listing(w / "sub"), complete);
  for (const auto& e : fs::directory_iterator(w))
    EXPECT_EQ(e.path().filename().string().find("partial"), std::string::npos) << e.path();
}

// An output folder that cannot be made, or an --out that is a file: exit 5 naming the path.
TEST_F(RobustPaths, OutputFolderErrorsExitFive) {
  const auto file_at = [](const std::string& rel) {
    return [=](const fs::path& w) { testing::WriteText(w / rel, "a file\n"); };
  };
  const std::string build =
      Bin("fungraph-build").string() + " --scene " + Scenes() + "/900001 --detector oracle --out ";
  const std::string slice = Bin("fungraph-dataset").string() + " slice --coco " +
                            (Fixture() / "coco.json").string() + " --images " +
                            (Fixture() / "images").string() + " --out ";
  const std::string export_cmd = Bin("fungraph-eval").string() + " export --graphs " + Graphs() +
                                 " --scenes " + Scenes() + " --out ";
  const std::string synth = Bin("fungraph-synth").string() + " --preset tiny --frames 2 --out ";
  const std::string project =
      Bin("fungraph-dataset").string() + " project --scenes " + Scenes() + " --out ";
  const std::string query = Bin("fungraph-query").string() + " --graph " + Graphs() +
                            "/900001/graph.json --task 'open the door' --out ";
  const std::string seg = Bin("fungraph-eval").string() + " seg --scenes " + Scenes() +
                          " --graphs " + Graphs() + " --out ";
  const std::string bench = Bin("fungraph-bench").string() + " run --suite " +
                            (testing::SourceDir() / "configs/suites/regression.json").string() +
                            " --out ";
  const std::string blocked = "{W}/file/out";
  const std::vector<std::string> names = {"{W}/file", "is a file, not a folder"};
  const std::vector<Row> rows = {
      {"build_component_file", file_at("file"), build + blocked, 5, names, blocked},
      {"slice_component_file", file_at("file"), slice + blocked, 5, names, blocked},
      {"export_component_file", file_at("file"), export_cmd + blocked, 5, names, blocked},
      {"synth_component_file", file_at("file"), synth + blocked, 5, names, blocked},
      {"project_component_file", file_at("file"), project + blocked, 5, names, blocked},
      {"query_component_file", file_at("file"), query + blocked + "/a.json", 5, names, blocked},
      {"seg_component_file", file_at("file"), seg + blocked + "/s.json", 5, names, blocked},
      {"bench_component_file", file_at("file"), bench + blocked, 5, names, blocked},
      {"build_out_is_file",
       file_at("file"),
       build + "{W}/file",
       5,
       {"{W}/file", "not a folder"},
       ""},
      {"slice_out_is_file",
       file_at("file"),
       slice + "{W}/file",
       5,
       {"{W}/file", "output path exists and is not a folder"},
       ""},
      {"export_out_is_file",
       file_at("file"),
       export_cmd + "{W}/file",
       5,
       {"{W}/file", "output path exists and is not a folder"},
       ""},
      {"project_out_is_file",
       file_at("file"),
       project + "{W}/file",
       5,
       {"{W}/file", "not a folder"},
       ""},
      {"seg_out_is_folder",
       [](const fs::path& w) { fs::create_directories(w / "s.json"); },
       seg + "{W}/s.json --overwrite",
       5,
       {"{W}/s.json", "output path is a folder"},
       ""},
  };
  for (const auto& row : rows) {
    const fs::path w = work_ / row.name;
    fs::create_directories(w);
    CheckRow(row, w);
    if (row.name.find("file") != std::string::npos && fs::exists(w / "file")) {
      EXPECT_TRUE(fs::is_regular_file(w / "file")) << row.name;
      EXPECT_EQ(testing::ReadText(w / "file"), "a file\n") << row.name;
    }
  }
}

// Two runs writing one --out: the second is refused while the first holds the lock, and a run
// killed with SIGKILL leaves no lock that blocks the next one.
TEST_F(RobustPaths, SecondWriterOfOneOutIsRefused) {
  const fs::path out = work_ / "scenes";
  const std::string first =
      Bin("fungraph-synth").string() + " --out " + out.string() +
      " --visit-id 900001 --preset kitchen --frames 400 --size 640x480 --log-level quiet";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + first).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const fs::path visit_lock = out / ".900001.fungraph-lock";
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(visit_lock) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(fs::exists(visit_lock)) << "the first run never took its lock";
  const auto second = RunTool(Bin("fungraph-synth").string() + " --out " + out.string() +
                                  " --visit-id 900001 --preset tiny --frames 2",
                              work_ / "second.err");
  EXPECT_EQ(second.code, 5) << second.err;
  EXPECT_NE(second.err.find("another fungraph run (pid " + std::to_string(pid)), std::string::npos)
      << second.err;
  EXPECT_NE(second.err.find((out / "900001").string()), std::string::npos) << second.err;
  EXPECT_NE(second.err.find("--preset kitchen"), std::string::npos) << second.err;
  // Killed half-way: no scene, no partial one, and the next run is not blocked.
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_FALSE(fs::exists(out / "900001"));
  const auto third = RunTool(Bin("fungraph-synth").string() + " --out " + out.string() +
                                 " --visit-id 900001 --preset tiny --frames 2",
                             work_ / "third.err");
  EXPECT_EQ(third.code, 0) << third.err;
  EXPECT_TRUE(fs::exists(out / "900001/900001_laser_scan.ply"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename(), "900001") << "left behind: " << e.path();
}

// A symlink loop among input frames or submission files is bad input naming the path (exit 3),
// not an internal error.
TEST_F(RobustPaths, SymlinkLoopsAmongInputsAreNamed) {
  const auto loop_frame = [&](const fs::path& w) {
    fs::copy(Fixture() / "scenes", w / "scenes", fs::copy_options::recursive);
    for (const auto& v : fs::directory_iterator(w / "scenes/900001"))
      if (fs::is_directory(v.path() / "hires_wide")) {
        const fs::path loop = v.path() / "hires_wide" / (v.path().filename().string() + "_1.jpg");
        fs::create_symlink(loop.filename(), loop);  // points at itself
      }
  };
  const auto loop_mask = [&](const fs::path& w) {
    fs::copy(Fixture() / "submission", w / "sub", fs::copy_options::recursive);
    for (const auto& e : fs::directory_iterator(w / "sub/predicted_masks")) {
      fs::remove(e.path());
      fs::create_symlink(e.path().filename(), e.path());
      break;
    }
  };
  const std::vector<Row> rows = {
      {"build_frame_loop",
       loop_frame,
       Bin("fungraph-build").string() + " --scene {W}/scenes/900001 --detector oracle --out {W}/g",
       3,
       {"hires_wide", "_1.jpg", "symbolic links"},
       "{W}/g/900001"},
      {"queries_mask_loop",
       loop_mask,
       Bin("fungraph-eval").string() + " queries --scenes " + Scenes() +
           " --pred {W}/sub --out {W}/q.json",
       3,
       {"{W}/sub/predicted_masks/", "symbolic links"},
       ""},
  };
  for (const auto& row : rows) {
    const fs::path w = work_ / row.name;
    fs::create_directories(w);
    CheckRow(row, w);
  }
  EXPECT_FALSE(fs::exists(work_ / "queries_mask_loop/q.json"));
}

}  // namespace
}  // namespace fungraph
