#pragma once
// Runs a suite: for every scene x variant, the stages
//   synth (synthetic scenes only) -> detect -> build -> export Task 1
//                                               \-> query -> export Task 2
// each through the stage cache (stage_cache.h), so a variant that changes only grounding reuses
// the graph, and one that changes only post-detection thresholds reuses the detections (the first
// build of a scene records the detections it used; later builds read them back, which gives the
// same graph byte for byte). Scenes run in parallel, at most `jobs` at a time (memory is bounded
// by that many scenes); the variants of a scene run one after the other. Each finished scene x
// variant writes <out>/runs/<variant>/<scene>.json; the tables are computed from those records
// (tables.h), so shards of one suite can run on many machines and be gathered afterwards.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/bench/stage_cache.h"
#include "fungraph/bench/suite.h"

namespace fungraph::bench {

struct RunOptions {
  std::filesystem::path out_dir;
  std::filesystem::path cache_dir;          // empty: <out_dir>/cache
  std::vector<std::string> sets;            // --set overrides applied to every variant
  size_t jobs = 1;                          // scenes in flight at once
  size_t shard_index = 0, shard_count = 1;  // run the scenes with index % count == index
  std::vector<std::string> variants;        // only these (empty: every variant of the suite)
  bool quiet_stages = true;                 // keep the stages' own progress lines out of the log
};

// The record of one finished scene x variant (<out>/runs/<variant>/<scene>.json).
struct RunRecord {
  std::string scene, variant;
  std::filesystem::path scenes_root;               // <root>/<scene>/ holds the scene
  std::filesystem::path graph_json;                // the built graph
  std::filesystem::path task1_dir, task2_dir;      // submissions (task2 empty without queries)
  std::filesystem::path answers_json;              // fungraph-query answers (empty without queries)
  nlohmann::json keys = nlohmann::json::object();  // stage -> cache key
  nlohmann::json cache = nlohmann::json::object();         // stage -> "hit" | "miss"
  nlohmann::json graph_counts = nlohmann::json::object();  // objects, elements, edges
  nlohmann::json ToJson() const;
  static RunRecord FromJson(const nlohmann::json& j, const std::string& source);
};

struct RunSummary {
  size_t runs = 0;                            // scene x variant pairs done
  std::map<std::string, StageCounts> stages;  // cache hits and misses per stage
  double wall_seconds = 0;
  std::vector<std::string> warnings;
  nlohmann::json ToJson() const;
};

// Scene indices of one shard (index % count == shard_index), in suite order.
std::vector<size_t> ShardScenes(size_t num_scenes, size_t shard_index, size_t shard_count);
// Parses "K/N" (0 <= K < N); kUsage otherwise.
void ParseShard(const std::string& text, size_t& index, size_t& count);

RunSummary RunSuite(const Suite& suite, const RunOptions& options);

std::filesystem::path RunRecordPath(const std::filesystem::path& out_dir,
                                    const std::string& variant, const std::string& scene);
// Every record of the suite's scenes x `variants` under out_dir. Missing ones are an error
// (kMissingInput) naming them: a shard has not finished.
std::vector<RunRecord> ReadRunRecords(const Suite& suite, const std::filesystem::path& out_dir,
                                      const std::vector<std::string>& variants);

// Visits of the suite that appear in its training_splits lists (warned about by run).
std::vector<std::string> VisitsInTrainingSplits(const Suite& suite);

}  // namespace fungraph::bench
