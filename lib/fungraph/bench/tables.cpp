#include "fungraph/bench/tables.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "fungraph/bench/paper_results.h"
#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/scenes_io.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace fungraph::bench {
namespace {

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string Percent(const json& v) {
  if (!v.is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", 100.0 * v.get<double>());
  return buf;
}

std::string Cell(const TableColumn& c, const json& v) {
  if (v.is_null()) return "-";
  switch (c.kind) {
    case TableColumn::Kind::kPercent:
      return Percent(v);
    case TableColumn::Kind::kCount:
      return v.is_number() ? std::to_string(v.get<int64_t>()) : v.dump();
    case TableColumn::Kind::kNumber: {
      if (!v.is_number()) return v.dump();
      std::ostringstream out;
      out << v.get<double>();
      return out.str();
    }
    case TableColumn::Kind::kText:
      break;
  }
  return v.is_string() ? v.get<std::string>() : v.dump();
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string LatexEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '_' || c == '%' || c == '&' || c == '#')
      out += std::string("\\") + c;
    else
      out += c;
  }
  return out;
}

// "foot_push" -> "Foot Push", as the paper names the affordances.
std::string AffordanceTitle(const std::string& name) {
  std::string out;
  bool up = true;
  for (char c : name) {
    if (c == '_') {
      out += ' ';
      up = true;
    } else {
      out += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
      up = false;
    }
  }
  return out;
}

const eval::ClassScores* FindClass(const eval::SegmentationResult& r, const std::string& name) {
  for (const auto& c : r.classes)
    if (c.name == name) return &c;
  return nullptr;
}

const VariantScores& Scores(const SuiteScores& s, const std::string& variant) {
  const auto it = s.variants.find(variant);
  if (it == s.variants.end())
    throw Error(ErrorKind::kUsage, {}, "no scores for variant (was it run?)", variant);
  return it->second;
}

// A row's AP, AP50, AP25, AP10 cells after its first cell.
std::vector<json> ApCells(json first, double ap, double ap50, double ap25, double ap10) {
  return {std::move(first), Num(ap), Num(ap50), Num(ap25), Num(ap10)};
}

std::vector<TableColumn> ApColumns() {
  using K = TableColumn::Kind;
  return {{"ap", "AP", "\\textbf{AP}", K::kPercent},
          {"ap50", "AP50", "\\textbf{AP$_{50}$}", K::kPercent},
          {"ap25", "AP25", "\\textbf{AP$_{25}$}", K::kPercent},
          {"ap10", "AP10", "\\textbf{AP$_{10}$}", K::kPercent}};
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

Table Table1(const Suite& suite) {
  using K = TableColumn::Kind;
  Table t;
  t.id = "I";
  t.name = "table1_detection_map";
  t.caption = "2D functional interactive element detection (COCO mAP, as pycocotools).";
  t.columns = {{"model", "Model", "\\textbf{Model}", K::kText},
               {"dataset", "Dataset", "\\textbf{Dataset}", K::kText},
               {"map", "mAP50:95", "\\textbf{mAP}$_{50:95}^{\\emph{val}}$", K::kPercent},
               {"map50", "mAP50", "\\textbf{mAP}$_{50}^{\\emph{val}}$", K::kPercent}};
  for (const auto& e : suite.tables.table1) {
    const auto result =
        eval::EvaluateCocoBoxes(io::ReadCoco(e.gt), io::ReadCocoResults(e.results), e.results);
    t.rows.push_back({"fungraph, " + e.gt.parent_path().filename().string() + ", " + e.model,
                      {e.model, e.dataset, Num(result.map), Num(result.map50)}});
  }
  if (suite.paper_reference)
    for (const auto& r : PaperTable1())
      t.rows.push_back({"paper", {r.model, r.dataset, r.map, r.map50}});
  return t;
}

Table Table2(const Suite& suite, const SuiteScores& scores) {
  using K = TableColumn::Kind;
  Table t;
  t.id = "II";
  t.name = "table2_affordance_ap";
  t.caption = "3D functional element segmentation by affordance (SceneFun3D Task 1 AP; classes " +
              suite.classes + ").";
  t.columns = {{"affordance", "Affordance", "\\textbf{Affordance}", K::kText}};
  for (auto& c : ApColumns()) t.columns.push_back(c);
  for (const auto& variant : suite.tables.table2_variants) {
    const auto& r = Scores(scores, variant).task1;
    const std::string source =
        SourceLabel(suite, FindVariant(suite, variant)) + ", variant " + variant;
    for (const auto& name : PaperAffordanceOrder(suite.classes == "paper7")) {
      const auto* c = FindClass(r, name);
      if (!c) continue;
      t.rows.push_back({source, ApCells(AffordanceTitle(name), c->ap, c->ap50, c->ap25, c->ap10)});
    }
    t.rows.push_back({source, ApCells("Average", r.ap, r.ap50, r.ap25, r.ap10)});
  }
  if (suite.paper_reference)
    for (const auto& p : PaperTable2())
      t.rows.push_back({"paper", {p.label, p.ap, p.ap50, p.ap25, p.ap10}});
  return t;
}

Table Table3(const Suite& suite, const SuiteScores& scores) {
  using K = TableColumn::Kind;
  Table t;
  t.id = "III";
  t.name = "table3_confidence_ablation";
  t.caption = "Impact of the detection confidence threshold (" + suite.tables.table3_key +
              ") on 3D segmentation.";
  t.columns = {{"confidence", "Confidence", "\\textbf{Confidence}", K::kNumber}};
  for (auto& c : ApColumns()) t.columns.push_back(c);
  for (double v : suite.tables.table3_values) {
    const std::string variant =
        DerivedVariantName(suite.tables.table3_variant, suite.tables.table3_key, v);
    const auto& r = Scores(scores, variant).task1;
    t.rows.push_back({SourceLabel(suite, FindVariant(suite, variant)) + ", variant " +
                          suite.tables.table3_variant,
                      ApCells(v, r.ap, r.ap50, r.ap25, r.ap10)});
  }
  if (suite.paper_reference)
    for (const auto& p : PaperTable3())
      t.rows.push_back({"paper", {p.confidence, p.ap, p.ap50, p.ap25, p.ap10}});
  return t;
}

Table Table4(const Suite& suite, const SuiteScores& scores) {
  using K = TableColumn::Kind;
  Table t;
  t.id = "IV";
  t.name = "table4_task_grounding";
  t.caption = "Task-driven affordance grounding: per-query success (IoU >= " +
              std::to_string(suite.success_iou).substr(0, 4) + " and > 0), " +
              suite.tables.table4_baseline + " vs " + JoinNames(suite.tables.table4_methods) + ".";
  t.columns = {{"scene", "Scene", "\\textbf{Scene}", K::kText},
               {"queries", "#Queries", "\\textbf{\\#Queries}", K::kCount},
               {"baseline_ap25", "ConceptGraphs AP25", "AP$_{25}$", K::kPercent},
               {"baseline_ap_gt0", "ConceptGraphs AP>0", "AP$_{>0}$", K::kPercent},
               {"method_ap25", "FunGraph AP25", "AP$_{25}$", K::kPercent},
               {"method_ap_gt0", "FunGraph AP>0", "AP$_{>0}$", K::kPercent}};
  t.latex_header = {
      {"\\textbf{Scene}", "\\textbf{\\#Queries}", "\\multicolumn{2}{c|}{\\textbf{ConceptGraphs}}",
       "\\multicolumn{2}{c}{\\textbf{FunGraph (ours)}}"},
      {"", "", "AP$_{25}$", "AP$_{>0}$", "AP$_{25}$", "AP$_{>0}$"}};
  const auto& base = Scores(scores, suite.tables.table4_baseline).queries;
  auto rate_of = [](const eval::GroundingSuccessResult& r, const std::string& visit) {
    for (const auto& s : r.scenes)
      if (s.visit_id == visit) return s;
    return eval::GroundingRate{visit, 0, 0, 0, NAN, NAN};
  };
  for (const auto& method_name : suite.tables.table4_methods) {
    const auto& method = Scores(scores, method_name).queries;
    if (!base || !method) throw Error(ErrorKind::kUsage, {}, "Table IV needs the query stage");
    std::string source = SourceLabel(suite, FindVariant(suite, method_name));
    if (suite.tables.table4_methods.size() > 1) source += ", variant " + method_name;
    for (const auto& m : method->scenes) {
      const auto b = rate_of(*base, m.visit_id);
      t.rows.push_back({source,
                        {m.visit_id, m.num_queries, Num(b.rate25), Num(b.rate_any), Num(m.rate25),
                         Num(m.rate_any)}});
    }
    t.rows.push_back(
        {source,
         {"Total", method->total.num_queries, Num(base->total.rate25), Num(base->total.rate_any),
          Num(method->total.rate25), Num(method->total.rate_any)}});
  }
  if (suite.paper_reference)
    for (const auto& p : PaperTable4())
      t.rows.push_back(
          {"paper", {p.scene, p.queries, p.cg_ap25, p.cg_ap_gt0, p.fg_ap25, p.fg_ap_gt0}});
  return t;
}

}  // namespace

std::string SourceLabel(const Suite& suite, const VariantSpec* variant) {
  std::set<std::string> detectors;
  for (const auto& s : suite.scenes) {
    const DetectorSpec& d = variant ? DetectorOf(s, *variant) : s.detector;
    std::string label = d.kind == "dnn" ? "dnn:" + d.model.filename().string() : d.kind;
    if (!d.objects.empty()) label = "elements " + label + ", objects " + d.objects;
    detectors.insert(label);
  }
  std::string d;
  for (const auto& k : detectors) d += (d.empty() ? "" : "+") + k;
  return "fungraph, " + suite.scene_set + ", " + d;
}

SuiteScores ScoreRuns(const Suite& suite, const std::vector<RunRecord>& records) {
  SuiteScores out;
  const eval::ClassSet classes = eval::ParseClassSet(suite.classes);
  std::map<std::string, std::vector<eval::EvalUnit>> units;
  std::map<std::string, std::vector<eval::QueryInput>> queries;
  std::map<std::string, bool> has_queries;
  for (const auto& r : records) {
    auto& v = out.variants[r.variant];
    v.variant = r.variant;
    v.graph_counts[r.scene] = r.graph_counts;
    eval::ReadReport report;
    auto u = eval::BuildUnitsFromScenes(r.scenes_root, {r.scene}, eval::GtEncoding::kTask1);
    eval::AttachPredictions(u, r.task1_dir, eval::GtEncoding::kTask1, report);
    for (auto& x : u) units[r.variant].push_back(std::move(x));
    if (!r.task2_dir.empty()) {
      has_queries[r.variant] = true;
      auto q = eval::LoadQueries(r.scenes_root, {r.scene}, r.task2_dir, report, classes);
      for (auto& x : q) queries[r.variant].push_back(std::move(x));
    }
    // Warnings name submission files in the cache; keep them free of paths so the same runs
    // give the same bytes wherever their cache lives.
    for (std::string w : report.warnings) {
      for (const auto& [dir, name] :
           {std::pair{r.task1_dir.string(), "<task1>"}, {r.task2_dir.string(), "<task2>"}})
        for (size_t at; !dir.empty() && (at = w.find(dir)) != std::string::npos;)
          w.replace(at, dir.size(), name);
      out.warnings.push_back(r.variant + "/" + r.scene + ": " + w);
    }
  }
  for (auto& [name, v] : out.variants) {
    v.task1 = eval::ScoreSegmentation(units[name], eval::GtEncoding::kTask1, classes);
    if (has_queries[name])
      v.queries = eval::ScoreGroundingSuccess(queries[name], suite.success_iou);
  }
  return out;
}

std::string TableMarkdown(const Table& t) {
  std::ostringstream out;
  out << "**Table " << t.id << ".** " << t.caption << "\n\n|";
  for (const auto& c : t.columns) out << " " << c.title << " |";
  out << " Source |\n|";
  for (size_t i = 0; i <= t.columns.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& r : t.rows) {
    out << "|";
    for (size_t i = 0; i < t.columns.size(); ++i)
      out << " " << Cell(t.columns[i], r.cells[i]) << " |";
    out << " " << r.source << " |\n";
  }
  return out.str();
}

std::string TableLatex(const Table& t) {
  std::ostringstream out;
  std::string spec;
  for (size_t i = 0; i < t.columns.size(); ++i)
    spec += std::string(i ? "|" : "") +
            (i == 0 && t.columns[0].kind == TableColumn::Kind::kText ? "l" : "c");
  const size_t n = t.columns.size();
  out << "% Table " << t.id << " (fungraph-bench). " << t.caption << "\n"
      << "\\begin{table}[bt!]\n  \\footnotesize\n  \\centering\n  \\caption{"
      << LatexEscape(t.caption) << "}\n  \\begin{tabular}{" << spec << "}\n    \\toprule\n";
  if (t.latex_header.empty()) {
    out << "   ";
    for (size_t i = 0; i < n; ++i) out << (i ? " & " : " ") << t.columns[i].latex;
    out << " \\\\\n";
  } else {
    for (size_t k = 0; k < t.latex_header.size(); ++k) {
      out << "   ";
      for (size_t i = 0; i < t.latex_header[k].size(); ++i)
        out << (i ? " & " : " ") << t.latex_header[k][i];
      out << " \\\\\n" << (k + 1 < t.latex_header.size() ? "    \\midrule\n" : "");
    }
  }
  std::string source;
  for (const auto& r : t.rows) {
    if (r.source != source) {
      source = r.source;
      out << "    \\midrule\n    \\multicolumn{" << n << "}{l}{\\emph{" << LatexEscape(source)
          << "}} \\\\\n";
    }
    out << "   ";
    for (size_t i = 0; i < n; ++i)
      out << (i ? " & " : " ") << LatexEscape(Cell(t.columns[i], r.cells[i]));
    out << " \\\\\n";
  }
  out << "    \\bottomrule\n  \\end{tabular}\n\\end{table}\n";
  return out.str();
}

std::string TableCsv(const Table& t) {
  std::ostringstream out;
  for (const auto& c : t.columns) out << c.name << ",";
  out << "source\n";
  for (const auto& r : t.rows) {
    for (const auto& v : r.cells)
      out << CsvField(v.is_null() ? "" : v.is_string() ? v.get<std::string>() : v.dump()) << ",";
    out << CsvField(r.source) << "\n";
  }
  return out.str();
}

json TableJson(const Table& t) {
  json rows = json::array();
  for (const auto& r : t.rows) {
    json cells = json::object();
    for (size_t i = 0; i < t.columns.size(); ++i) cells[t.columns[i].name] = r.cells[i];
    rows.push_back({{"source", r.source}, {"cells", cells}});
  }
  json columns = json::array();
  for (const auto& c : t.columns) columns.push_back(c.name);
  return {{"format", "fungraph-bench-table"},
          {"version", 1},
          {"table", t.id},
          {"caption", t.caption},
          {"columns", columns},
          {"rows", rows}};
}

std::vector<fs::path> WriteTable(const Table& t, const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path base = dir / t.name;
  std::vector<fs::path> paths = {base.string() + ".md", base.string() + ".tex",
                                 base.string() + ".csv", base.string() + ".json"};
  io::WriteTextAtomically(paths[0], TableMarkdown(t));
  io::WriteTextAtomically(paths[1], TableLatex(t));
  io::WriteTextAtomically(paths[2], TableCsv(t));
  io::WriteJsonAtomically(paths[3], TableJson(t));
  return paths;
}

std::vector<Table> SuiteTables(const Suite& suite, const SuiteScores& scores) {
  std::vector<Table> tables;
  // A run of some variants only (--variant) writes the tables those variants make.
  auto have = [&](const std::vector<std::string>& variants, const char* table) {
    for (const auto& v : variants)
      if (!scores.variants.count(v)) {
        LogWarn("Table ", table, " not written: variant ", v, " was not run");
        return false;
      }
    return true;
  };
  if (!suite.tables.table1.empty()) tables.push_back(Table1(suite));
  if (!suite.tables.table2_variants.empty() && have(suite.tables.table2_variants, "II"))
    tables.push_back(Table2(suite, scores));
  if (!suite.tables.table3_variant.empty()) {
    std::vector<std::string> names;
    for (double v : suite.tables.table3_values)
      names.push_back(DerivedVariantName(suite.tables.table3_variant, suite.tables.table3_key, v));
    if (have(names, "III")) tables.push_back(Table3(suite, scores));
  }
  std::vector<std::string> table4_variants = suite.tables.table4_methods;
  table4_variants.push_back(suite.tables.table4_baseline);
  if (!suite.tables.table4_methods.empty() && have(table4_variants, "IV"))
    tables.push_back(Table4(suite, scores));
  return tables;
}

json SuiteMetrics(const Suite& suite, const SuiteScores& scores) {
  json m = json::object();
  for (const auto& [name, v] : scores.variants) {
    const std::string p = name + "/";
    m[p + "task1/ap"] = Num(v.task1.ap);
    m[p + "task1/ap50"] = Num(v.task1.ap50);
    m[p + "task1/ap25"] = Num(v.task1.ap25);
    m[p + "task1/ap10"] = Num(v.task1.ap10);
    m[p + "task1/predictions"] = v.task1.num_predictions;
    for (const auto& c : v.task1.classes) {
      if (!c.has_gt) continue;
      m[p + "task1/" + c.name + "/ap"] = Num(c.ap);
      m[p + "task1/" + c.name + "/ap25"] = Num(c.ap25);
    }
    if (v.queries) {
      m[p + "queries/total/count"] = v.queries->total.num_queries;
      m[p + "queries/total/ap25"] = Num(v.queries->total.rate25);
      m[p + "queries/total/ap_gt0"] = Num(v.queries->total.rate_any);
      for (const auto& s : v.queries->scenes) {
        m[p + "queries/" + s.visit_id + "/ap25"] = Num(s.rate25);
        m[p + "queries/" + s.visit_id + "/ap_gt0"] = Num(s.rate_any);
      }
    }
    for (const auto& [scene, counts] : v.graph_counts) {
      m[p + "graph/" + scene + "/objects"] = counts.value("objects", json(nullptr));
      m[p + "graph/" + scene + "/elements"] = counts.value("elements", json(nullptr));
    }
  }
  (void)suite;
  return m;
}

}  // namespace fungraph::bench
