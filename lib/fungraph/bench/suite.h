#pragma once
// A benchmark suite (configs/suites/*.json, format "fungraph-suite" version 1; docs/cli/bench.md):
// the scenes (synthetic presets generated on demand, or SceneFun3D visits), the detection source
// of each scene, the variants (named config overlays) and the paper tables to write. Parsing
// checks everything before anything runs and reports every problem at once with its JSON path
// ("/variants/2/set/detection_filter.min_confidence: unknown key ...").

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/options.h"

namespace fungraph::bench {

inline constexpr const char* kSuiteFormat = "fungraph-suite";
inline constexpr int kSuiteVersion = 1;

// Where a scene's 2D detections come from (fungraph-build --detector).
struct DetectorSpec {
  std::string kind = "oracle";                    // "oracle" | "file" | "dnn"
  nlohmann::json set = nlohmann::json::object();  // {"oracle.miss_rate": 0.1, ...}
  std::filesystem::path detections;               // file
  std::filesystem::path model, weights, classes;  // dnn
  // Paired object detector (detect/paired_source.h): "" (this detector gives objects too),
  // "oracle" or "file" (object_detections, e.g. a second model's saved detections).
  std::string objects;
  std::filesystem::path object_detections;
};

struct SceneSpec {
  std::string id;  // the visit id: output names, table rows
  // Exactly one of: a synthetic scene (the "synth" option group: preset, seed, frames, size, ...)
  // generated into the cache, or a SceneFun3D visit under `scenefun3d_root`.
  std::optional<nlohmann::json> synthetic;
  std::filesystem::path scenefun3d_root;
  std::string video_id;  // empty: the visit's first video
  std::string stream = "hires";
  DetectorSpec detector;
  std::string json_path;  // "/scenes/3", for messages
};

struct VariantSpec {
  std::string name;                               // [A-Za-z0-9._+=-]+, unique
  std::filesystem::path config;                   // base config file (empty: the tools' defaults)
  nlohmann::json set = nlohmann::json::object();  // {"group.key": value}
  bool queries = true;  // run query + Task 2 export (false: build and Task 1 only)
  // Replaces every scene's detector (compare detectors on the same scenes); unset: the scene's.
  std::optional<DetectorSpec> detector;
  std::string json_path;
};

// One Table I row: a detector's COCO results on a COCO dataset (fungraph-eval coco).
struct CocoEntry {
  std::string model, dataset;  // "RT-DETR", "ST"
  std::filesystem::path gt, results;
};

struct TablesSpec {
  std::vector<CocoEntry> table1;             // Table I: 2D detection mAP (empty: not written)
  std::vector<std::string> table2_variants;  // Table II: per-affordance AP, a block per variant
  std::string table3_variant;                // Table III: theta_bbox ablation around this variant
  std::string table3_key;  //   option key varied ("detection_filter.min_element_confidence")
  std::vector<double> table3_values;        //   one row per value
  std::string table4_baseline;              // Table IV: ConceptGraphs-style baseline
  std::vector<std::string> table4_methods;  //   vs FunGraph variants, a block per method
};

struct Suite {
  std::filesystem::path path;  // the suite file
  std::string name;
  std::string description;
  std::string scene_set;  // label of our rows: "fungraph, <scene_set>, <detector>"
  std::vector<SceneSpec> scenes;
  std::vector<VariantSpec> variants;  // as written, plus the Table III variants (generated)
  int frame_stride = 1;
  size_t max_frames = 0;
  std::string classes = "all";  // "all" (official) | "paper7" (the paper's seven affordances)
  double success_iou = 0.25;
  TablesSpec tables;
  bool paper_reference = false;                        // the paper's published numbers beside ours
  std::vector<std::filesystem::path> training_splits;  // visit lists a detector was trained on
};

struct SuiteLoadOptions {
  std::filesystem::path scenes_root;  // replaces every SceneFun3D root (--scenes-root)
  std::vector<std::string> sets;      // --set group.key=value, applied to every variant
  bool check_inputs_exist = true;     // scenes, visits, files named by the suite
};

// Reads and checks a suite. Throws kMissingInput when the file is absent and kConfig listing every
// problem (JSON path: what is wrong) otherwise.
Suite LoadSuite(const std::filesystem::path& path, const SuiteLoadOptions& options = {});
Suite ParseSuite(const nlohmann::json& j, const std::filesystem::path& path,
                 const SuiteLoadOptions& options = {});

// The name of the variant that sets `key` = `value` on `base` ("fungraph+key=0.3").
std::string DerivedVariantName(const std::string& base, const std::string& key,
                               const nlohmann::json& value);
// `base` with `key` set to `value` (and the derived name).
VariantSpec DeriveVariant(const VariantSpec& base, const std::string& key,
                          const nlohmann::json& value);
const VariantSpec* FindVariant(const Suite& suite, const std::string& name);
// The detector of `scene` in `variant`: the variant's when it names one, else the scene's.
const DetectorSpec& DetectorOf(const SceneSpec& scene, const VariantSpec& variant);

// The config a variant's tools read: its base file, then `scene_set` (a scene's detector options),
// then the variant's "set" values, then `cli_sets` (--set).
Config VariantConfig(const VariantSpec& variant, const std::vector<std::string>& cli_sets,
                     const nlohmann::json& scene_set = nlohmann::json::object());

// Problems of a variant's options: unknown groups, unknown keys, wrong types, failed checks, over
// every option group a fungraph tool declares. Empty when all is well.
std::vector<std::string> VariantOptionProblems(const VariantSpec& variant,
                                               const std::vector<std::string>& cli_sets);

}  // namespace fungraph::bench
