#pragma once
// Result files of fungraph-eval: JSON (machine-readable, with the counts behind every score),
// Markdown and LaTeX tables laid out like the FunGraph paper's tables (II: per-affordance
// AP/AP50/AP25/AP10; IV: per-scene grounding success), and CSV. JSON and CSV hold fractions in
// [0, 1] at full precision (null/empty where a class has no GT); the tables print percentages
// with one decimal, as the paper does.

#include <nlohmann/json.hpp>
#include <string>

#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/segmentation_ap.h"

namespace fungraph::eval {

nlohmann::json SegmentationToJson(const SegmentationResult& r);
std::string SegmentationMarkdown(const SegmentationResult& r);
std::string SegmentationLatex(const SegmentationResult& r);
std::string SegmentationCsv(const SegmentationResult& r);

nlohmann::json GroundingSuccessToJson(const GroundingSuccessResult& r);
std::string GroundingSuccessMarkdown(const GroundingSuccessResult& r);
std::string GroundingSuccessLatex(const GroundingSuccessResult& r);
std::string GroundingSuccessCsv(const GroundingSuccessResult& r);

nlohmann::json CocoToJson(const CocoEvalResult& r);
std::string CocoMarkdown(const CocoEvalResult& r);

}  // namespace fungraph::eval
