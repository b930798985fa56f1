#pragma once
// The edge of the eval jobs (commands.h): the JSON record of each job's typed result, and the
// files a job writes beside <out>.json (Markdown, LaTeX, CSV; report.h lays out the tables).
// ToJson of a job's result is exactly what the job wrote to its out_json.

#include <nlohmann/json.hpp>
#include <string>

#include "fungraph/eval/commands.h"
#include "fungraph/eval/submission_io.h"

namespace fungraph::eval {

// How a submission was read: warnings, leniencies (listed and counted per kind), what the
// official scripts would refuse.
nlohmann::json ReadReportJson(const ReadReport& r);

nlohmann::json ToJson(const SegmentationJob& job, const SegmentationJobResult& r);
nlohmann::json ToJson(const QueriesJob& job, const QueriesJobResult& r);
nlohmann::json ToJson(const CocoJob& job, const CocoEvalResult& r);
nlohmann::json ToJson(const ExportResult& r);
nlohmann::json ToJson(const ValidateResult& r);
nlohmann::json ToJson(const LinksJob& job, const LinksJobResult& r);

std::string QueriesMarkdown(const QueriesJob& job, const QueriesJobResult& r);
// Per-visit totals, then each visit's elements.
std::string LinksMarkdown(const LinksJobResult& r);

// <out>.json and the files beside it (same stem), each written atomically.
void WriteSegmentationFiles(const SegmentationJob& job, const SegmentationJobResult& r);
void WriteQueriesFiles(const QueriesJob& job, const QueriesJobResult& r);
void WriteCocoFiles(const CocoJob& job, const CocoEvalResult& r);
void WriteLinksFiles(const LinksJob& job, const LinksJobResult& r);

}  // namespace fungraph::eval
