#include "fungraph/bench/golden.h"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"

using nlohmann::json;

namespace fungraph::bench {
namespace {

double ToleranceFor(const json& tolerances, const std::string& metric) {
  double tol = 0;
  for (const auto& [pattern, value] : tolerances.items())
    if (value.is_number() && fnmatch(pattern.c_str(), metric.c_str(), 0) == 0)
      tol = std::max(tol, value.get<double>());
  return tol;
}

std::string Text(const json& v) {
  if (v.is_null()) return "-";
  if (v.is_number_float()) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

}  // namespace

CheckResult CompareWithGolden(const json& golden, const json& metrics, const std::string& source) {
  if (!golden.is_object() || JsonFormatOf(golden) != kGoldenFormat || !golden.contains("metrics") ||
      !golden.at("metrics").is_object())
    ThrowBadInput(source, std::string("not a golden file: expected {\"format\": \"") +
                              kGoldenFormat + "\", \"metrics\": {...}}");
  const json& expected = golden.at("metrics");
  const json& tolerances = OptionalJsonObject(golden, "tolerances", source, "top level");
  CheckResult r;
  std::set<std::string> names;
  for (const auto& [k, v] : expected.items()) names.insert(k), (void)v;
  for (const auto& [k, v] : metrics.items()) names.insert(k), (void)v;
  for (const auto& name : names) {
    ++r.compared;
    const bool in_golden = expected.contains(name), in_current = metrics.contains(name);
    MetricChange c;
    c.metric = name;
    c.golden = in_golden ? expected.at(name) : json(nullptr);
    c.current = in_current ? metrics.at(name) : json(nullptr);
    c.tolerance = ToleranceFor(tolerances, name);
    if (!in_golden || !in_current) {
      c.what = in_golden ? "missing" : "new";
      r.changes.push_back(c);
      continue;
    }
    if (c.golden == c.current) continue;
    if (c.golden.is_number() && c.current.is_number() &&
        std::abs(c.golden.get<double>() - c.current.get<double>()) <= c.tolerance)
      continue;
    c.what = "changed";
    r.changes.push_back(c);
  }
  return r;
}

json MakeGolden(const std::string& suite_name, const json& metrics, const json& previous) {
  json g = {{"format", kGoldenFormat},
            {"version", 1},
            {"suite", suite_name},
            {"metrics", metrics},
            {"tolerances", json::object()}};
  if (previous.is_object() && previous.contains("tolerances"))
    g["tolerances"] = previous["tolerances"];
  if (previous.is_object() && previous.contains("_comment")) g["_comment"] = previous["_comment"];
  return g;
}

std::string ChangesText(const std::vector<MetricChange>& changes) {
  size_t w = 6;
  for (const auto& c : changes) w = std::max(w, c.metric.size());
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s  %-12s %-12s %-12s %-9s %s\n", static_cast<int>(w),
                "metric", "golden", "current", "difference", "tolerance", "");
  out += line;
  for (const auto& c : changes) {
    std::string diff = "-";
    if (c.golden.is_number() && c.current.is_number()) {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%+.6g", c.current.get<double>() - c.golden.get<double>());
      diff = buf;
    }
    char tol[40];
    std::snprintf(tol, sizeof tol, "%g", c.tolerance);
    std::snprintf(line, sizeof line, "%-*s  %-12s %-12s %-12s %-9s %s\n", static_cast<int>(w),
                  c.metric.c_str(), Text(c.golden).c_str(), Text(c.current).c_str(), diff.c_str(),
                  tol, c.what.c_str());
    out += line;
  }
  return out;
}

}  // namespace fungraph::bench
