#pragma once
// Threshold sweeps: the cross product of option values over a base variant, run through the same
// stage cache as `run` (so a sweep over post-detection thresholds reuses the detections, and one
// over grounding options reuses the graphs), reported as one table row per setting with the best
// setting by a named metric.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/bench/suite.h"
#include "fungraph/bench/tables.h"

namespace fungraph::bench {

struct GridAxis {
  std::string key;  // "detection_filter.min_element_confidence"
  std::vector<nlohmann::json> values;
};

// "KEY=V1,V2,..." or "KEY=A:B:STEP" (A, A+STEP, ... up to B inclusive, printed with the step's
// decimals). Values that parse as JSON numbers or booleans are those; others are strings. kUsage
// for malformed text.
GridAxis ParseGridAxis(const std::string& text);

struct SweepPoint {
  std::string variant;                 // derived variant name
  std::vector<nlohmann::json> values;  // one per axis
};

// Every point of the grid over `base`, in row-major order (last axis fastest).
std::vector<SweepPoint> SweepPoints(const VariantSpec& base, const std::vector<GridAxis>& grid);
VariantSpec SweepVariant(const VariantSpec& base, const std::vector<GridAxis>& grid,
                         const SweepPoint& point);

// Metric names a sweep can rank by: task1.ap, task1.ap50, task1.ap25, task1.ap10, queries.ap25,
// queries.ap_gt0. NaN when the variant has no such score.
double SweepMetric(const VariantScores& scores, const std::string& metric);
void CheckSweepMetric(const std::string& metric);  // kUsage naming the allowed names

// One row per point: the axis values, then the Task 1 AP columns and (with queries) AP25 / AP>0.
Table SweepTable(const Suite& suite, const VariantSpec& base, const std::vector<GridAxis>& grid,
                 const std::vector<SweepPoint>& points, const SuiteScores& scores);
// The point with the highest `metric` (first on ties; -1 when every value is NaN).
int BestPoint(const std::vector<SweepPoint>& points, const SuiteScores& scores,
              const std::string& metric);

}  // namespace fungraph::bench
