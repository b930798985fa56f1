// fungraph-query: answers task queries ("Open the freezer") on a FunGraph scene graph with the
// functional-element nodes that ground them (docs/cli/query.md).

#include "app_common.h"
#include "fungraph/core/error.h"
#include "fungraph/query/grounding.h"
#include "fungraph/query/run_queries.h"
#include "llm_flags.h"

int main(int argc, char** argv) {
  using namespace fungraph;
  CLI::App app{"Ground task descriptions on a FunGraph scene graph", "fungraph-query"};
  app::CommonFlags flags;
  app::AddCommonFlags(app, flags);
  query::QueryJob job;
  std::string graph_path, descriptions_path, out_path, grounder, answer_kind;
  app::LlmFlags llm_flags;
  app.add_option("--graph", graph_path, "graph.json (or its folder) written by fungraph-build")
      ->required();
  auto* task =
      app.add_option("--task", job.task, "one task description, e.g. \"Open the freezer\"");
  auto* desc = app.add_option("--descriptions", descriptions_path,
                              "SceneFun3D <visit>_descriptions.json (release or pre-release)");
  task->excludes(desc);
  desc->excludes(task);
  app.add_option("--out", out_path, "answers JSON to write")->required();
  app.add_option("--grounder", grounder,
                 "rules (default, offline) or llm (overrides query.grounder)");
  app.add_option("--answer-kind", answer_kind,
                 "elements (default, FunGraph) or objects (ConceptGraphs-style baseline: object "
                 "nodes; overrides query.answer_kind)");
  app::AddLlmFlags(app, llm_flags);
  return app::Run(app, argc, argv, [&] {
    Config config = app::LoadConfig(flags);
    if (!grounder.empty()) config.AddOverrides({"query.grounder=" + grounder});
    if (!answer_kind.empty()) config.AddOverrides({"query.answer_kind=" + answer_kind});
    app::ApplyLlmFlags(config, llm_flags);
    const auto options = config.Get(query::QueryOptions::Table());
    const auto llm_options = config.Get(llm::LlmOptions::Table());
    config.CheckOverridesConsumed();
    job.graph_json = graph_path;
    job.descriptions = descriptions_path;
    job.out = out_path;
    if (job.task.empty() && job.descriptions.empty())
      throw Error(ErrorKind::kUsage, {}, "give --task or --descriptions");
    const auto guard = app::LimitThreads(flags.threads);
    if (job.out.has_parent_path()) io::CreateOutputFolder(job.out.parent_path());
    if (std::filesystem::is_directory(job.out))
      throw Error(ErrorKind::kOutput, job.out.string(), "output path is a folder", {},
                  "--out names the answers .json file");
    // Only the llm grounder talks to a server: the rules need no client (nor its checks).
    std::unique_ptr<llm::ChatClient> chat;
    if (options.grounder == "llm") chat = llm::MakeChatClient(llm_options);
    job.chat = chat.get();
    const auto lock = app::LockOutput(job.out, argc, argv);
    query::RunQueryJob(job, options);
    // <stem>.config_used.json (and <stem>.llm_usage.json) beside the answers: two runs into one
    // folder keep their own records.
    auto beside_out = [&](const std::string& suffix) {
      std::filesystem::path p = job.out;
      return p.replace_filename(job.out.stem().string() + suffix);
    };
    if (chat) app::ReportLlmUsage(*chat, beside_out(".llm_usage.json"));
    app::WriteConfigUsed(beside_out(".config_used.json"), config, argc, argv,
                         {{"graph", graph_path},
                          {"descriptions", descriptions_path},
                          {"task", job.task},
                          {"out", out_path}});
  });
}
