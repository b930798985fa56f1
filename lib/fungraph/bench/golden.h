#pragma once
// Regression check of a suite's metrics against a golden file (tests/golden/*.json, format
// "fungraph-golden" version 1): {"suite": name, "metrics": {"<variant>/task1/ap25": 0.83, ...},
// "tolerances": {"<metric or glob>": absolute tolerance}}. Runs are deterministic, so every metric
// must be equal unless a tolerance names it; a metric that appears or disappears is a change too.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fungraph::bench {

inline constexpr const char* kGoldenFormat = "fungraph-golden";
// Exit code of `fungraph-bench check` when a metric moved beyond its tolerance (after the codes
// every tool shares, docs/conventions.md).
inline constexpr int kExitCheckFailed = 7;

struct MetricChange {
  std::string metric;
  nlohmann::json golden, current;  // null: absent (or NaN)
  double tolerance = 0;
  std::string what;  // "changed", "new", "missing"
};

struct CheckResult {
  size_t compared = 0;
  std::vector<MetricChange> changes;  // beyond tolerance, sorted by metric
  bool ok() const { return changes.empty(); }
};

// Throws kBadInput naming `source` when the golden file is malformed.
CheckResult CompareWithGolden(const nlohmann::json& golden, const nlohmann::json& metrics,
                              const std::string& source);
// A golden file for `metrics`, keeping the tolerances of `previous` (may be null).
nlohmann::json MakeGolden(const std::string& suite_name, const nlohmann::json& metrics,
                          const nlohmann::json& previous);
// A plain-text table of the changes: metric, golden, current, difference, tolerance.
std::string ChangesText(const std::vector<MetricChange>& changes);

}  // namespace fungraph::bench
