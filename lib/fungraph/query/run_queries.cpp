#include "fungraph/query/run_queries.h"

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/graph_json.h"
#include "fungraph/query/grounding_io.h"

namespace fungraph::query {

GroundingResult RunQueryJob(const QueryJob& job, const QueryOptions& options) {
  if (job.task.empty() == job.descriptions.empty())
    throw Error(ErrorKind::kUsage, {}, "give exactly one of --task and --descriptions",
                job.task.empty() ? "neither" : "both");
  if (job.out.empty()) throw Error(ErrorKind::kUsage, {}, "--out is required");
  RequireUtf8(job.task, "--task", "task text");  // it goes into the answers and the LLM request
  const SceneGraph graph = io::ReadSceneGraph(job.graph_json);
  std::vector<TaskQuery> queries;
  if (!job.task.empty())
    queries.push_back({"task-0", job.task});
  else
    queries = ReadTaskQueries(job.descriptions, graph.scene_id);
  auto grounder = MakeGrounder(options, job.chat);
  LogInfo("grounding ", queries.size(), " task(s) on scene '", graph.scene_id, "' (",
          graph.nodes().size(), " nodes) with the ", grounder->name(), " grounder, answering ",
          grounder->answer_kind());
  GroundingResult result = GroundAll(graph, queries, *grounder);
  size_t answered = 0;
  for (const auto& a : result.answers) answered += a.node_ids.empty() ? 0 : 1;
  LogInfo("answered ", answered, " of ", result.answers.size(), " task(s); writing ",
          job.out.string());
  WriteGroundingFile(job.out, result);
  return result;
}

}  // namespace fungraph::query
