#pragma once
// The job fungraph-query runs: read a graph and its task queries, ground them, write the answers.

#include <filesystem>
#include <string>

#include "fungraph/query/grounding.h"

namespace fungraph::query {

struct QueryJob {
  std::filesystem::path graph_json;    // <dir>/graph.json (or the folder)
  std::string task;                    // one task text, or
  std::filesystem::path descriptions;  // a SceneFun3D descriptions.json
  std::filesystem::path out;           // answers JSON
  llm::ChatClient* chat = nullptr;     // for query.grounder "llm"
};

// Exactly one of task / descriptions must be set (kUsage otherwise). Throws the readers' and
// grounders' errors. Writes job.out atomically and returns what it wrote.
GroundingResult RunQueryJob(const QueryJob& job, const QueryOptions& options);

}  // namespace fungraph::query
