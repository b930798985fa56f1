// fungraph-view: one self-contained HTML page per scene graph (three.js, no server), with the
// scan, task answers and evaluation outcomes when given (docs/cli/view.md).

#include <iostream>

#include "app_common.h"
#include "fungraph/view/view_job.h"

int main(int argc, char** argv) {
  using namespace fungraph;
  CLI::App app{"Write a scene graph as a self-contained HTML viewer page", "fungraph-view"};
  app::CommonFlags flags;
  app::AddCommonFlags(app, flags);
  view::ViewJob job;
  std::string graph_path, scene_path, answers_path, eval_path, out_path;
  app.add_option("--graph", graph_path, "graph.json (or its folder) written by fungraph-build")
      ->required();
  app.add_option("--scene", scene_path,
                 "ROOT/<visit_id>: the scene (laser scan dimmed behind the graph, camera "
                 "trajectories; synthetic scenes also give per-element outcomes)");
  app.add_option("--answers", answers_path, "fungraph-query answers JSON (task list)");
  app.add_option("--eval", eval_path,
                 "fungraph-eval links result, or seg result (with --scene): true / false "
                 "positive and missed elements");
  app.add_option("--points-budget", job.options.points_budget,
                 "most points in the page, graph and scan together")
      ->capture_default_str();
  app.add_option("--out", out_path, "HTML page to write")->required();
  app.add_flag("--overwrite", job.overwrite, "replace an existing page");
  return app::Run(app, argc, argv, [&] {
    Config config = app::LoadConfig(flags);
    job.association = config.Get(eval::ScanAssociationOptions::Table());
    config.CheckOverridesConsumed();
    job.graph_json = graph_path;
    job.scene_dir = scene_path;
    job.answers_json = answers_path;
    job.eval_json = eval_path;
    job.out_html = out_path;
    const auto guard = app::LimitThreads(flags.threads);
    const auto summary = view::RunViewJob(job);
    // Beside the page, named after it: a folder may hold pages of several scenes.
    app::WriteConfigUsed(std::filesystem::path(out_path + ".config_used.json"), config, argc, argv,
                         {{"graph", graph_path},
                          {"scene", scene_path},
                          {"answers", answers_path},
                          {"eval", eval_path},
                          {"out", out_path},
                          {"points_budget", job.options.points_budget}});
    std::cout << summary.dump() << "\n";
  });
}
