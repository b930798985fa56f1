#include "fungraph/bench/sweep.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

using nlohmann::json;

namespace fungraph::bench {
namespace {

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {"task1.ap",   "task1.ap50",   "task1.ap25",
                                                 "task1.ap10", "queries.ap25", "queries.ap_gt0"};
  return names;
}

[[noreturn]] void BadGrid(const std::string& text, const std::string& what) {
  throw Error(ErrorKind::kUsage, {}, "--grid " + what, text,
              "expected KEY=V1,V2,... or KEY=A:B:STEP, e.g. "
              "detection_filter.min_element_confidence=0.2:0.6:0.1");
}

json ParseValue(const std::string& s) {
  const json v = TryParseJson(s).value_or(nullptr);
  if (v.is_number() || v.is_boolean()) return v;
  return s;
}

size_t Decimals(const std::string& number) {
  const auto dot = number.find('.');
  if (dot == std::string::npos) return 0;
  size_t n = 0;
  for (size_t i = dot + 1; i < number.size() && std::isdigit(static_cast<unsigned char>(number[i]));
       ++i)
    ++n;
  return n;
}

}  // namespace

GridAxis ParseGridAxis(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    BadGrid(text, "needs KEY=VALUES");
  GridAxis axis;
  axis.key = text.substr(0, eq);
  if (axis.key.find('.') == std::string::npos) BadGrid(text, "key must be group.key");
  const std::string values = text.substr(eq + 1);
  if (values.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream in(values);
    std::string part;
    while (std::getline(in, part, ':')) parts.push_back(part);
    if (parts.size() != 3) BadGrid(text, "range must be A:B:STEP");
    double a = 0, b = 0, step = 0;
    try {
      size_t used = 0;
      a = std::stod(parts[0], &used);
      if (used != parts[0].size()) throw std::invalid_argument(parts[0]);
      b = std::stod(parts[1], &used);
      if (used != parts[1].size()) throw std::invalid_argument(parts[1]);
      step = std::stod(parts[2], &used);
      if (used != parts[2].size()) throw std::invalid_argument(parts[2]);
    } catch (const std::exception&) {
      BadGrid(text, "range bounds and step must be numbers");
    }
    if (!(step > 0) || !std::isfinite(a) || !std::isfinite(b) || b < a)
      BadGrid(text, "range needs A <= B and STEP > 0");
    const size_t n = static_cast<size_t>(std::floor((b - a) / step + 1e-9)) + 1;
    if (n > 1000) BadGrid(text, "range has more than 1000 values");
    const int decimals =
        static_cast<int>(std::max({Decimals(parts[0]), Decimals(parts[1]), Decimals(parts[2])}));
    for (size_t i = 0; i < n; ++i) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.*f", decimals, a + static_cast<double>(i) * step);
      axis.values.push_back(ParseValue(buf));
    }
  } else {
    std::stringstream in(values);
    std::string item;
    while (std::getline(in, item, ',')) {
      if (item.empty()) BadGrid(text, "has an empty value");
      axis.values.push_back(ParseValue(item));
    }
  }
  if (axis.values.empty()) BadGrid(text, "has no value");
  return axis;
}

std::vector<SweepPoint> SweepPoints(const VariantSpec& base, const std::vector<GridAxis>& grid) {
  std::vector<SweepPoint> points;
  std::vector<size_t> idx(grid.size(), 0);
  if (grid.empty()) return points;
  while (true) {
    SweepPoint p;
    for (size_t a = 0; a < grid.size(); ++a) p.values.push_back(grid[a].values[idx[a]]);
    p.variant = SweepVariant(base, grid, p).name;
    points.push_back(std::move(p));
    size_t a = grid.size();
    while (a > 0) {
      --a;
      if (++idx[a] < grid[a].values.size()) break;
      idx[a] = 0;
      if (a == 0) return points;
    }
  }
}

VariantSpec SweepVariant(const VariantSpec& base, const std::vector<GridAxis>& grid,
                         const SweepPoint& point) {
  VariantSpec v = base;
  for (size_t a = 0; a < grid.size(); ++a) v = DeriveVariant(v, grid[a].key, point.values[a]);
  return v;
}

void CheckSweepMetric(const std::string& metric) {
  for (const auto& m : MetricNames())
    if (m == metric) return;
  std::string all;
  for (const auto& m : MetricNames()) all += (all.empty() ? "" : ", ") + m;
  throw Error(ErrorKind::kUsage, {}, "unknown --metric", metric, "allowed: " + all);
}

double SweepMetric(const VariantScores& s, const std::string& metric) {
  CheckSweepMetric(metric);
  if (metric == "task1.ap") return s.task1.ap;
  if (metric == "task1.ap50") return s.task1.ap50;
  if (metric == "task1.ap25") return s.task1.ap25;
  if (metric == "task1.ap10") return s.task1.ap10;
  if (!s.queries) return NAN;
  return metric == "queries.ap25" ? s.queries->total.rate25 : s.queries->total.rate_any;
}

Table SweepTable(const Suite& suite, const VariantSpec& base, const std::vector<GridAxis>& grid,
                 const std::vector<SweepPoint>& points, const SuiteScores& scores) {
  using K = TableColumn::Kind;
  Table t;
  t.id = "sweep";
  t.name = "sweep";
  t.caption = "Sweep over " + std::to_string(points.size()) + " settings of variant " + base.name +
              " (" + suite.scene_set + ").";
  auto latex = [](std::string s) {
    for (size_t i = s.find('_'); i != std::string::npos; i = s.find('_', i + 2)) s.insert(i, "\\");
    return s;
  };
  for (const auto& a : grid) t.columns.push_back({a.key, a.key, latex(a.key), K::kNumber});
  for (const auto& m : MetricNames()) t.columns.push_back({m, m, latex(m), K::kPercent});
  for (const auto& p : points) {
    const auto it = scores.variants.find(p.variant);
    if (it == scores.variants.end()) throw Error(ErrorKind::kUsage, {}, "no scores for", p.variant);
    TableRow row{SourceLabel(suite), {}};
    for (const auto& v : p.values) row.cells.push_back(v);
    for (const auto& m : MetricNames()) {
      const double x = SweepMetric(it->second, m);
      row.cells.push_back(std::isfinite(x) ? json(x) : json(nullptr));
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

int BestPoint(const std::vector<SweepPoint>& points, const SuiteScores& scores,
              const std::string& metric) {
  int best = -1;
  double best_value = -INFINITY;
  for (size_t i = 0; i < points.size(); ++i) {
    const auto it = scores.variants.find(points[i].variant);
    if (it == scores.variants.end()) continue;
    const double v = SweepMetric(it->second, metric);
    if (std::isfinite(v) && v > best_value) best_value = v, best = static_cast<int>(i);
  }
  return best;
}

}  // namespace fungraph::bench
