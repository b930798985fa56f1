// fungraph-bench: the paper's tables, threshold sweeps and CI regression checks over a suite of
// scenes x variants, one command each (docs/cli/bench.md). All work is in lib/fungraph/bench.

#include <cstdlib>
#include <iostream>

#include "app_common.h"
#include "fungraph/bench/golden.h"
#include "fungraph/bench/naming_sheet.h"
#include "fungraph/bench/runner.h"
#include "fungraph/bench/sweep.h"
#include "fungraph/bench/tables.h"
#include "fungraph/core/logging.h"
#include "fungraph/graph/build_io.h"
#include "fungraph/io/files.h"

namespace fs = std::filesystem;
namespace fb = fungraph::bench;
using nlohmann::json;

namespace {

// The command line, for the lock file of check's default --out (set in main).
int argc_ = 0;
char** argv_ = nullptr;

struct SuiteFlags {
  std::string suite, out, cache, shard, scenes_root;
  size_t jobs = 1;
  std::vector<std::string> variants;
};

void AddSuiteFlags(CLI::App* sub, SuiteFlags& f, bool out_required) {
  sub->add_option("--suite", f.suite, "suite JSON (configs/suites/*.json)")->required();
  auto* out = sub->add_option("--out", f.out, "output folder (tables/, runs/, metrics.json)");
  if (out_required) out->required();
  sub->add_option("--cache", f.cache, "stage cache folder (default OUT/cache; may be shared)");
  sub->add_option("--jobs", f.jobs, "scenes processed at once (memory: one scene each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  sub->add_option("--scenes-root", f.scenes_root, "SceneFun3D data root for the suite's visits");
}

fb::Suite Load(const SuiteFlags& f, const fungraph::app::CommonFlags& common) {
  fb::SuiteLoadOptions o;
  o.scenes_root = f.scenes_root;
  o.sets = common.sets;
  return fb::LoadSuite(f.suite, o);
}

fb::RunOptions Options(const SuiteFlags& f, const fungraph::app::CommonFlags& common) {
  fb::RunOptions o;
  o.out_dir = f.out;
  o.cache_dir = f.cache;
  o.sets = common.sets;
  o.jobs = f.jobs;
  o.variants = f.variants;
  if (!f.shard.empty()) fb::ParseShard(f.shard, o.shard_index, o.shard_count);
  return o;
}

void PrintSummary(const fb::RunSummary& s) {
  std::cout << "runs " << s.runs << "  wall " << s.wall_seconds << " s  cache";
  for (const auto& [stage, c] : s.stages)
    std::cout << "  " << stage << " " << c.hits << " hit / " << c.misses << " miss";
  std::cout << "\n";
}

// Scores the runs. The readers warn per file (an object-only graph's empty Task 1 file, a query
// without a mask); those are expected in a benchmark and kept in metrics.json, so the log gets
// their count only.
fb::SuiteScores Score(const fb::Suite& suite, const std::vector<fb::RunRecord>& records,
                      const fs::path& out) {
  const fungraph::LogLevel level = fungraph::GetLogLevel();
  if (level == fungraph::LogLevel::kInfo || level == fungraph::LogLevel::kWarn)
    fungraph::SetLogLevel(fungraph::LogLevel::kError);
  fb::SuiteScores scores = fb::ScoreRuns(suite, records);
  fungraph::SetLogLevel(level);
  if (!scores.warnings.empty())
    fungraph::LogWarn(scores.warnings.size(),
                      " scoring warnings (empty prediction files, queries without a mask), listed "
                      "in ",
                      (out / "metrics.json").string());
  return scores;
}

// <out>/metrics.json: every metric, flat (what check compares), and the scoring warnings.
void WriteMetrics(const fb::Suite& suite, const fb::SuiteScores& scores, const fs::path& out) {
  fungraph::io::WriteJsonAtomically(out / "metrics.json",
                                    {{"format", "fungraph-bench-metrics"},
                                     {"version", 1},
                                     {"suite", suite.name},
                                     {"metrics", fb::SuiteMetrics(suite, scores)},
                                     {"warnings", scores.warnings}});
}

// Scores the runs and writes tables/ and metrics.json under out; returns the scores.
fb::SuiteScores WriteResults(const fb::Suite& suite, const fs::path& out,
                             const std::vector<std::string>& variants) {
  const fb::SuiteScores scores = Score(suite, fb::ReadRunRecords(suite, out, variants), out);
  for (const auto& t : fb::SuiteTables(suite, scores)) {
    for (const auto& p : fb::WriteTable(t, out / "tables")) fungraph::LogInfo("wrote ", p.string());
    std::cout << fb::TableMarkdown(t) << "\n";
  }
  WriteMetrics(suite, scores, out);
  return scores;
}

std::vector<std::string> AllVariants(const fb::Suite& suite) {
  std::vector<std::string> v;
  for (const auto& x : suite.variants) v.push_back(x.name);
  return v;
}

// Draws the sweep's CSV as a PNG with scripts/plot_sweep.py (matplotlib).
void Plot(const fs::path& csv, const fs::path& png, const std::string& x_key, const char* argv0) {
  const fs::path script = fs::path(argv0).parent_path() / "plot_sweep.py";
  const fs::path source_script = fs::path(FUNGRAPH_SOURCE_DIR) / "scripts" / "plot_sweep.py";
  const fs::path use = fs::exists(script) ? script : source_script;
  // Debian's python3-matplotlib lives with /usr/bin/python3; a python3 earlier on PATH (a
  // virtualenv, pyenv) may lack it. FUNGRAPH_PYTHON picks another interpreter.
  const char* env_python = std::getenv("FUNGRAPH_PYTHON");
  const std::string python = env_python                       ? env_python
                             : fs::exists("/usr/bin/python3") ? "/usr/bin/python3"
                                                              : "python3";
  const std::string cmd = "'" + python + "' '" + use.string() + "' '" + csv.string() + "' '" +
                          png.string() + "' --x '" + x_key + "'";
  if (std::system(cmd.c_str()) != 0)
    throw fungraph::Error(fungraph::ErrorKind::kOutput, png.string(),
                          "the plot failed (needs python3-matplotlib; --no-plot skips it)", cmd);
  std::cout << "plot " << png.string() << "\n";
}

// fungraph-bench sweep: the grid's variants over one base variant, their table and the best one.
void Sweep(const SuiteFlags& sweep_flags, const std::vector<std::string>& grid,
           const std::string& base_variant, const std::string& metric, bool no_plot,
           const fungraph::app::CommonFlags& common, const char* argv0) {
  fb::Suite suite = Load(sweep_flags, common);
  fb::CheckSweepMetric(metric);
  const fb::VariantSpec* base =
      base_variant.empty() ? &suite.variants.front() : fb::FindVariant(suite, base_variant);
  if (!base)
    throw fungraph::Error(fungraph::ErrorKind::kUsage, {}, "no variant named", base_variant);
  const fb::VariantSpec base_copy = *base;
  std::vector<fb::GridAxis> axes;
  for (const auto& g : grid) axes.push_back(fb::ParseGridAxis(g));
  const auto points = fb::SweepPoints(base_copy, axes);
  std::vector<std::string> names;
  std::vector<std::string> problems;
  for (const auto& p : points) {
    fb::VariantSpec v = fb::SweepVariant(base_copy, axes, p);
    for (const auto& problem : fb::VariantOptionProblems(v, common.sets))
      problems.push_back(v.name + ": " + problem);
    names.push_back(v.name);
    if (!fb::FindVariant(suite, v.name)) suite.variants.push_back(std::move(v));
  }
  if (!problems.empty()) {
    std::string all;
    for (const auto& p : problems) all += "\n  " + p;
    throw fungraph::Error(fungraph::ErrorKind::kConfig, sweep_flags.suite, "bad sweep:" + all);
  }
  fb::RunOptions options = Options(sweep_flags, common);
  options.variants = names;
  const auto summary = fb::RunSuite(suite, options);
  PrintSummary(summary);
  const fs::path out = sweep_flags.out;
  fungraph::io::WriteJsonAtomically(out / "report.json", summary.ToJson());
  const auto scores = Score(suite, fb::ReadRunRecords(suite, out, names), out);
  WriteMetrics(suite, scores, out);
  const fb::Table t = fb::SweepTable(suite, base_copy, axes, points, scores);
  const auto paths = fb::WriteTable(t, out);
  std::cout << fb::TableMarkdown(t) << "\n";
  const int best = fb::BestPoint(points, scores, metric);
  json best_json = nullptr;
  if (best >= 0) {
    best_json = {
        {"variant", points[static_cast<size_t>(best)].variant},
        {"metric", metric},
        {"value",
         fb::SweepMetric(scores.variants.at(points[static_cast<size_t>(best)].variant), metric)}};
    for (size_t a = 0; a < axes.size(); ++a)
      best_json["setting"][axes[a].key] = points[static_cast<size_t>(best)].values[a];
    std::cout << "best by " << metric << ": " << best_json["setting"].dump() << " ("
              << best_json["value"] << ")\n";
  } else {
    std::cout << "best by " << metric << ": none (no finite value)\n";
  }
  fungraph::io::WriteJsonAtomically(out / "best.json", best_json);
  if (!no_plot) Plot(paths[2], out / "sweep.png", axes.front().key, argv0);
}

// fungraph-bench check: runs the suite and compares its metrics with the golden file; returns the
// exit code.
int Check(SuiteFlags check_flags, const std::string& golden, bool update,
          const fungraph::app::CommonFlags& common) {
  const fb::Suite suite = Load(check_flags, common);
  if (check_flags.out.empty())
    check_flags.out = (fs::temp_directory_path() / ("fungraph-check-" + suite.name)).string();
  const auto lock = fungraph::app::LockOutput(check_flags.out, argc_, argv_);
  const auto summary = fb::RunSuite(suite, Options(check_flags, common));
  PrintSummary(summary);
  const auto scores = WriteResults(suite, check_flags.out, AllVariants(suite));
  const json metrics = fb::SuiteMetrics(suite, scores);
  const json previous = fs::exists(golden) ? fungraph::io::ReadJsonFile(golden) : json(nullptr);
  if (update) {
    if (previous.is_object()) {
      const auto diff = fb::CompareWithGolden(previous, metrics, golden);
      if (!diff.ok()) std::cout << fb::ChangesText(diff.changes);
      std::cout << diff.changes.size() << " of " << diff.compared << " metrics changed\n";
    }
    fungraph::io::WriteJsonAtomically(golden, fb::MakeGolden(suite.name, metrics, previous));
    std::cout << "updated " << golden << "\n";
    return 0;
  }
  if (!previous.is_object())
    fungraph::ThrowMissingInput(golden, "no golden file (create it with --update)");
  const auto result = fb::CompareWithGolden(previous, metrics, golden);
  if (result.ok()) {
    std::cout << "check passed: " << result.compared << " metrics equal the golden file " << golden
              << "\n";
    return 0;
  }
  std::cout << "check FAILED: " << result.changes.size() << " of " << result.compared
            << " metrics moved beyond tolerance\n"
            << fb::ChangesText(result.changes);
  return fb::kExitCheckFailed;
}

struct NamingSheetFlags {
  fungraph::graph::BuildInputSpec input;
  std::vector<std::string> graphs;
  size_t n = 50;
  uint64_t seed = 1;
  std::string out;
  bool overwrite = false;
};

// fungraph-bench naming-sheet: the Table V rating material (docs/llm.md).
void RunNamingSheet(const NamingSheetFlags& f) {
  std::vector<std::pair<std::string, fs::path>> named;
  for (const auto& g : f.graphs) named.push_back(fb::ParseNamerGraphFlag(g));
  const auto graphs = fb::ReadNamerGraphs(named);
  const auto in = fungraph::graph::OpenBuildInput(f.input);
  const auto lock = fungraph::app::LockOutput(f.out, argc_, argv_);
  fungraph::io::CreateOutputFolder(f.out);
  const fs::path ratings = fs::path(f.out) / "ratings.csv";
  // A filled rating sheet is hours of work: never replaced by accident.
  if (!f.overwrite && fs::exists(ratings))
    throw fungraph::Error(fungraph::ErrorKind::kOutput, ratings.string(),
                          "a rating sheet already exists", "", "use --overwrite to replace it");
  const fb::NamingSheet sheet = fb::SampleNamingSheet(*in.sequence, graphs, f.n, f.seed);
  if (sheet.elements.empty())
    throw fungraph::Error(fungraph::ErrorKind::kBadInput, graphs.front().path.string(),
                          "no element of the graph is seen inside a frame of the sequence",
                          in.sequence->name(),
                          "give the --scene (and --video) the graphs were built from");
  if (sheet.elements.size() < f.n)
    fungraph::LogWarn("only ", sheet.elements.size(), " elements with a view (--n ", f.n, ")");
  if (sheet.without_view > 0)
    fungraph::LogWarn(sheet.without_view,
                      " sampled element(s) skipped: their box lies in no frame of the sequence");
  for (const auto& p : fb::WriteNamingSheet(*in.sequence, sheet, f.seed, f.out))
    fungraph::LogInfo("wrote ", p.string());
  std::cout << sheet.elements.size() << " elements x " << sheet.namers.size() << " namers; rate "
            << ratings.string()
            << " (correct|partial|wrong), then: fungraph-bench naming-score --ratings "
            << ratings.string() << "\n";
}

// Table V: per namer, rows handle / knob / button / other / total with N and C / P / W.
fb::Table NamingTable(const std::map<std::string, fb::NamerScore>& scores) {
  using K = fb::TableColumn::Kind;
  fb::Table t;
  t.id = "V";
  t.name = "table5_naming";
  t.caption = "Element names rated correct (C), partially correct (P) or wrong (W), in %";
  t.columns = {{"group", "Element", "", K::kText},
               {"n", "N", "N", K::kCount},
               {"correct", "C", "C", K::kPercent},
               {"partial", "P", "P", K::kPercent},
               {"wrong", "W", "W", K::kPercent}};
  auto row = [](const std::string& group, const fb::RatingCounts& c) {
    const double n = static_cast<double>(c.n());
    return std::vector<json>{group, c.n(), c.correct / n, c.partial / n, c.wrong / n};
  };
  for (const auto& [namer, s] : scores) {
    for (const auto& g : fb::ElementGroups())
      if (s.groups.count(g)) t.rows.push_back({namer, row(g, s.groups.at(g))});
    t.rows.push_back({namer, row("total", s.total)});
  }
  return t;
}

// fungraph-bench naming-score: prints Table V from a filled rating sheet.
void RunNamingScore(const std::string& ratings_path, const std::string& out) {
  const auto rows = fb::ReadRatingsCsv(ratings_path);
  if (rows.empty()) fungraph::ThrowBadInput(ratings_path, "the rating sheet has no rows");
  const auto scores = fb::ScoreRatings(rows);
  const fb::Table t = NamingTable(scores);
  std::cout << fb::TableMarkdown(t) << "\n";
  if (out.empty()) return;
  json counts;
  for (const auto& [namer, s] : scores) {
    auto c = [](const fb::RatingCounts& x) {
      return json{{"n", x.n()}, {"correct", x.correct}, {"partial", x.partial}, {"wrong", x.wrong}};
    };
    counts[namer]["total"] = c(s.total);
    for (const auto& [g, x] : s.groups) counts[namer]["groups"][g] = c(x);
  }
  const auto lock = fungraph::app::LockOutput(out, argc_, argv_);
  fungraph::io::WriteJsonAtomically(out, {{"format", "fungraph-naming-score"},
                                          {"version", 1},
                                          {"ratings", ratings_path},
                                          {"counts", counts},
                                          {"table", fb::TableJson(t)}});
  fungraph::LogInfo("wrote ", out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fungraph-bench: the paper's tables, threshold sweeps and regression checks"};
  app.require_subcommand(1);
  app.fallthrough();
  fungraph::app::CommonFlags common;
  fungraph::app::AddCommonFlags(app, common);

  SuiteFlags run_flags;
  auto* run = app.add_subcommand(
      "run", "run a suite (build -> query -> export -> eval) and write its tables");
  AddSuiteFlags(run, run_flags, true);
  run->add_option("--shard", run_flags.shard,
                  "K/N: only the scenes with index % N == K (no tables)");
  run->add_option("--variant", run_flags.variants, "only these variants (repeatable)");

  SuiteFlags tables_flags;
  auto* tables = app.add_subcommand("tables", "gather the runs of every shard into the tables");
  AddSuiteFlags(tables, tables_flags, true);

  SuiteFlags sweep_flags;
  std::vector<std::string> grid;
  std::string base_variant, metric = "task1.ap25";
  bool no_plot = false;
  auto* sweep = app.add_subcommand("sweep", "cross product of option values over one variant");
  AddSuiteFlags(sweep, sweep_flags, true);
  sweep->add_option("--grid", grid, "KEY=V1,V2,... or KEY=A:B:STEP (repeatable)")->required();
  sweep->add_option("--variant", base_variant, "base variant (default: the suite's first)");
  sweep->add_option("--metric", metric, "metric that picks the best setting")
      ->capture_default_str();
  sweep->add_flag("--no-plot", no_plot, "skip the PNG plot (scripts/plot_sweep.py, matplotlib)");

  SuiteFlags check_flags;
  std::string golden;
  bool update = false;
  auto* check =
      app.add_subcommand("check", "run a suite and compare every metric with a golden file");
  AddSuiteFlags(check, check_flags, false);
  check->add_option("--golden", golden, "golden metrics (tests/golden/*.json)")->required();
  check->add_flag("--update", update, "rewrite the golden file with the current metrics");

  NamingSheetFlags sheet_flags;
  auto* naming_sheet = app.add_subcommand(
      "naming-sheet",
      "Table V: sample elements of builds that differ only in --namer; contact sheets and a "
      "blinded CSV rating sheet");
  naming_sheet->add_option("--scene", sheet_flags.input.scene_dir,
                           "SceneFun3D visit folder the graphs were built from");
  naming_sheet->add_option("--video", sheet_flags.input.video_id,
                           "video id inside the visit (default: the first)");
  naming_sheet->add_option("--stream", sheet_flags.input.stream, "hires or lowres frames")
      ->capture_default_str();
  naming_sheet->add_option("--rgbd-folder", sheet_flags.input.rgbd_folder,
                           "posed RGB-D folder the graphs were built from (instead of --scene)");
  naming_sheet->add_option("--graph", sheet_flags.graphs, "NAME=PATH/graph.json (repeatable)")
      ->required();
  naming_sheet->add_option("--n", sheet_flags.n, "elements to sample")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  naming_sheet->add_option("--seed", sheet_flags.seed, "sampling and row-order seed")
      ->capture_default_str();
  naming_sheet->add_option("--out", sheet_flags.out, "output folder")->required();
  naming_sheet->add_flag("--overwrite", sheet_flags.overwrite,
                         "replace an existing ratings.csv (and the sheets)");

  std::string ratings_path, score_out;
  auto* naming_score = app.add_subcommand(
      "naming-score", "Table V: Correct / Partial / Wrong per namer from a filled rating sheet");
  naming_score->add_option("--ratings", ratings_path, "the filled DIR/ratings.csv")->required();
  naming_score->add_option("--out", score_out, "also write the table and counts as JSON");

  int check_code = 0;
  const int rc = fungraph::app::Run(app, argc, argv, [&] {
    fungraph::app::LoadConfig(common);  // log level; --config is not used by the bench
    if (!common.config_path.empty())
      throw fungraph::Error(
          fungraph::ErrorKind::kUsage, {},
          "fungraph-bench takes no --config: variants name their configs in the suite",
          common.config_path);
    const auto threads = fungraph::app::LimitThreads(common.threads);
    argc_ = argc;
    argv_ = argv;
    std::unique_ptr<fungraph::io::OutputLock> lock;
    for (const auto* f : {&run_flags, &tables_flags, &sweep_flags})
      if (!f->out.empty()) {
        // Shards of one suite write one --out at once: each locks only its own shard.
        fs::path locked = f->out;
        if (!f->shard.empty()) {
          size_t k = 0, n = 1;
          fb::ParseShard(f->shard, k, n);
          locked /= "shard-" + std::to_string(k) + "-of-" + std::to_string(n);
        }
        lock = fungraph::app::LockOutput(locked, argc, argv);
        fungraph::io::CreateOutputFolder(f->out);
      }
    if (run->parsed()) {
      const fb::Suite suite = Load(run_flags, common);
      const auto summary = fb::RunSuite(suite, Options(run_flags, common));
      PrintSummary(summary);
      fungraph::io::WriteJsonAtomically(fs::path(run_flags.out) / "report.json", summary.ToJson());
      if (!run_flags.shard.empty()) {
        std::cout << "shard done; when every shard is: fungraph-bench tables --suite "
                  << run_flags.suite << " --out " << run_flags.out << "\n";
        return;
      }
      WriteResults(suite, run_flags.out,
                   run_flags.variants.empty() ? AllVariants(suite) : run_flags.variants);
    } else if (tables->parsed()) {
      const fb::Suite suite = Load(tables_flags, common);
      WriteResults(suite, tables_flags.out, AllVariants(suite));
    } else if (sweep->parsed()) {
      Sweep(sweep_flags, grid, base_variant, metric, no_plot, common, argv[0]);
    } else if (check->parsed()) {
      check_code = Check(check_flags, golden, update, common);
    } else if (naming_sheet->parsed() || naming_score->parsed()) {
      // No silent no-op: the rating tools read no options.
      if (!common.sets.empty())
        throw fungraph::Error(fungraph::ErrorKind::kUsage, {},
                              "naming-sheet and naming-score take no --set", common.sets.front());
      if (naming_sheet->parsed())
        RunNamingSheet(sheet_flags);
      else
        RunNamingScore(ratings_path, score_out);
    }
  });
  return rc != 0 ? rc : check_code;
}
