#pragma once
// Scores of a suite's runs, pooled over its scenes, and the paper's tables built from them, in the
// paper's numbering and layout (../shared/paper): Table I 2D detection COCO mAP, Table II
// per-affordance 3D segmentation AP / AP50 / AP25 / AP10, Table III the theta_bbox ablation,
// Table IV per-scene task grounding AP25 / AP>0 of a ConceptGraphs-style baseline and FunGraph.
// Every row says what produced it: "paper" (the published numbers, when the suite asks for them)
// or "fungraph, <scene set>, <detector>". Each table is written as Markdown, LaTeX (booktabs),
// CSV and JSON; JSON and CSV hold fractions at full precision, Markdown and LaTeX percentages
// with one decimal as the paper prints them.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/bench/runner.h"
#include "fungraph/bench/suite.h"
#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::bench {

struct VariantScores {
  std::string variant;
  eval::SegmentationResult task1;                       // pooled over the scenes
  std::optional<eval::GroundingSuccessResult> queries;  // when the variant runs queries
  std::map<std::string, nlohmann::json> graph_counts;   // scene -> counts
  size_t queries_dropped = 0;                           // by the class protocol (paper7)
};

struct SuiteScores {
  std::map<std::string, VariantScores> variants;
  std::vector<std::string> warnings;  // from reading the submissions
};

// Scores every record with the suite's protocol (classes, success IoU), exactly as
// fungraph-eval seg / queries score the same submissions.
SuiteScores ScoreRuns(const Suite& suite, const std::vector<RunRecord>& records);

// A table in a neutral form: columns, and rows grouped by what produced them.
struct TableColumn {
  std::string name;   // CSV / JSON key
  std::string title;  // Markdown header
  std::string latex;  // LaTeX header
  enum class Kind { kText, kPercent, kCount, kNumber } kind = Kind::kPercent;
};
struct TableRow {
  std::string source;                 // "paper" or "fungraph, <scene set>, <detector>"
  std::vector<nlohmann::json> cells;  // one per column; null prints "-"
};
struct Table {
  std::string id;    // "II"
  std::string name;  // file stem: "table2_affordance_ap"
  std::string caption;
  std::vector<TableColumn> columns;
  std::vector<std::vector<std::string>> latex_header;  // optional multi-row header (LaTeX only)
  std::vector<TableRow> rows;
};

std::string TableMarkdown(const Table& t);
std::string TableLatex(const Table& t);
std::string TableCsv(const Table& t);
nlohmann::json TableJson(const Table& t);
// Writes <dir>/<name>.{md,tex,csv,json}, each atomically; returns the paths.
std::vector<std::filesystem::path> WriteTable(const Table& t, const std::filesystem::path& dir);

// The tables the suite names (Table I also evaluates its COCO files).
std::vector<Table> SuiteTables(const Suite& suite, const SuiteScores& scores);

// Flat metrics "<variant>/task1/ap25" -> value (null for NaN) for regression checks.
nlohmann::json SuiteMetrics(const Suite& suite, const SuiteScores& scores);

// "fungraph, <scene set>, <detector>" for our rows.
std::string SourceLabel(const Suite& suite, const VariantSpec* variant = nullptr);

}  // namespace fungraph::bench
