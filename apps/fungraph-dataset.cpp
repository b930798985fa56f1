// fungraph-dataset: 2D detector training sets from SceneFun3D's 3D functional-element annotations
// (FunGraph Sec. III-B), and SAHI slicing of any COCO dataset (docs/cli/dataset.md).
//
//   fungraph-dataset project --scenes ROOT --out DIR [--shard K/N] [--visits ID,...]
//   fungraph-dataset merge --out DIR
//   fungraph-dataset slice --coco FILE --images DIR --out DIR [--size 640] [--overlap 0.2]
//   fungraph-dataset detect --coco FILE --images DIR --model X.onnx --classes X.names --out R.json
//
// Each subcommand is a row of the table in main(): its flags and its job. The library returns
// typed summaries; this file turns flags into option overrides and prints the summaries' fields.

#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>

#include "app_common.h"
#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/dataset/builder.h"
#include "fungraph/dataset/dataset_io.h"
#include "fungraph/dataset/slicing.h"
#include "fungraph/detect/coco_inference.h"
#include "fungraph/io/output_dir.h"
#include "fungraph/io/safe_paths.h"

namespace fs = std::filesystem;
using namespace fungraph;

namespace {

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

// A list of strings as a --set value: "a,b,c".
std::string ClassList(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& name : names) text += (text.empty() ? "" : ",") + name;
  return text;
}

struct Invocation {
  int argc;
  char** argv;
};

// Flags of project and merge that are shorthands for dataset.* options.
struct DatasetFlags {
  std::string split_lists, image_mode, masks;
  bool all_classes = false;

  void AddOverridesTo(Config& config) const {
    if (all_classes)
      config.AddOverrides({"dataset.classes=" + ClassList(dataset::AllClassNames())});
    if (!split_lists.empty())
      config.AddOverrides({"dataset.split=official", "dataset.split_lists_dir=" + split_lists});
    if (!image_mode.empty()) config.AddOverrides({"dataset.image_mode=" + image_mode});
    if (!masks.empty()) config.AddOverrides({"dataset.masks=" + masks});
  }
};

// The output folder of `project` may be resumed, but must be ours when it is not empty.
void CheckOutDir(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec))
    throw Error(ErrorKind::kOutput, out.string(), "--out exists and is not a folder");
  if (!fs::is_empty(out, ec) && !fs::is_directory(out / "scenes", ec))
    throw Error(ErrorKind::kOutput, out.string(),
                "--out is not empty and is not a fungraph-dataset output (no scenes/ folder)", "",
                "pick an empty or new folder");
}

void PrintSceneStage(const dataset::SceneStageSummary& s) {
  LogInfo("scenes: ", s.processed.size(), " processed, ", s.skipped_finished.size(),
          " already finished, ", s.failed.size(), " failed");
}

void PrintMerge(const dataset::MergeSummary& m, const fs::path& out) {
  for (const auto& [split, n] : m.images_per_split)
    LogInfo(split, ": ", n, " images (", m.background_per_split.at(split), " background), ",
            m.annotations_per_split.at(split), " annotations");
  if (!m.failed_scenes.empty())
    LogWarn(m.failed_scenes.size(), " scene(s) failed; see problems.json");
  if (m.problems > 0)
    LogWarn(m.problems, " problem(s) reported in ", (out / "problems.json").string());
}

void PrintSlice(const dataset::SliceFilesSummary& s, const fs::path& out) {
  LogInfo(s.images_in, " images -> ", s.slices, " slices, ", s.annotations, " annotations");
  if (!s.problems.empty())
    LogWarn(s.problems.size(), " problem(s); see ", (out / "problems.json").string());
}

// ---- project ----

struct ProjectArgs {
  dataset::SceneStageOptions stage;
  std::string shard;
  std::vector<std::string> visits;
  bool no_merge = false;
  DatasetFlags dataset;
};

CLI::App* AddProject(CLI::App& app, ProjectArgs& a) {
  auto* sub =
      app.add_subcommand("project", "Project annotations into frames and build the dataset");
  sub->add_option("--scenes", a.stage.scenes_root,
                  "folder of SceneFun3D visits (<root>/<visit_id>/)")
      ->required();
  sub->add_option("--out", a.stage.out_dir, "output folder (re-running resumes it)")->required();
  sub->add_option("--visits", a.visits, "only these visit ids (comma-separated)")->delimiter(',');
  sub->add_option("--shard", a.shard, "K/N: process the visits with index % N == K, no merge");
  sub->add_option("--split-lists", a.dataset.split_lists,
                  "official split lists folder (sets dataset.split=official)");
  sub->add_flag("--all-classes", a.dataset.all_classes,
                "all nine classes (keeps plug_in and unplug)");
  sub->add_option("--images", a.dataset.image_mode,
                  "symlink, copy or reencode (dataset.image_mode)");
  sub->add_option("--masks", a.dataset.masks, "none, polygon or rle (dataset.masks)");
  sub->add_flag("--no-merge", a.no_merge, "only the scene stage; run `merge` later");
  return sub;
}

void ParseShard(const std::string& shard, dataset::SceneStageOptions* stage) {
  if (shard.empty()) return;
  const auto slash = shard.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument(shard);
    stage->shard_index = std::stoi(shard.substr(0, slash));
    stage->shard_count = std::stoi(shard.substr(slash + 1));
  } catch (const std::exception&) {
    throw Error(ErrorKind::kUsage, {}, "malformed --shard", shard, "expected K/N, e.g. 3/16");
  }
}

void RunProject(ProjectArgs& a, Config& config, const Invocation& inv) {
  a.dataset.AddOverridesTo(config);
  const auto projection = config.Get(dataset::ProjectionOptions::Table());
  const auto options = config.Get(dataset::DatasetOptions::Table());
  config.CheckOverridesConsumed();
  ParseShard(a.shard, &a.stage);
  a.stage.visit_ids = a.visits;
  CheckOutDir(a.stage.out_dir);
  // A visit id names the file scenes/<visit>.json: refused before anything is written.
  for (const auto& v : a.visits) io::ValidateFileNameId(v, "visit id", "--visits");
  // Shards of one dataset write one --out at once: each locks only its own shard.
  const auto lock = app::LockOutput(
      a.stage.shard_count > 1 ? a.stage.out_dir / ("shard-" + std::to_string(a.stage.shard_index) +
                                                   "-of-" + std::to_string(a.stage.shard_count))
                              : a.stage.out_dir,
      inv.argc, inv.argv);
  PrintSceneStage(dataset::RunSceneStage(a.stage, projection, options));
  const auto write_config_used = [&] {
    app::WriteConfigUsed(a.stage.out_dir / "config_used.json", config, inv.argc, inv.argv,
                         {{"scenes", a.stage.scenes_root.string()}, {"shard", a.shard}});
  };
  if (a.stage.shard_count > 1 || a.no_merge) {
    write_config_used();
    LogInfo("scene stage done; run `fungraph-dataset merge --out ", a.stage.out_dir.string(),
            "` once every shard has finished");
    return;
  }
  // config_used.json only beside a finished dataset: a failed merge leaves the scene stage's
  // results (resumable) and no sign of a finished run.
  PrintMerge(dataset::MergeDataset(a.stage.out_dir, options), a.stage.out_dir);
  write_config_used();
}

// ---- merge ----

struct MergeArgs {
  fs::path out;
  DatasetFlags dataset;
};

CLI::App* AddMerge(CLI::App& app, MergeArgs& a) {
  auto* sub = app.add_subcommand("merge", "Combine scene results (all shards) into the dataset");
  sub->add_option("--out", a.out, "the folder the project shards wrote")->required();
  sub->add_option("--split-lists", a.dataset.split_lists, "official split lists folder");
  sub->add_flag("--all-classes", a.dataset.all_classes,
                "all nine classes (must match the scene stage)");
  sub->add_option("--images", a.dataset.image_mode,
                  "symlink, copy or reencode (dataset.image_mode)");
  return sub;
}

void RunMerge(MergeArgs& a, Config& config, const Invocation& inv) {
  a.dataset.AddOverridesTo(config);
  const auto options = config.Get(dataset::DatasetOptions::Table());
  config.CheckOverridesConsumed();
  const auto lock = app::LockOutput(a.out, inv.argc, inv.argv);
  PrintMerge(dataset::MergeDataset(a.out, options), a.out);
  app::WriteConfigUsed(a.out / "config_used_merge.json", config, inv.argc, inv.argv,
                       {{"out", a.out.string()}});
}

// ---- slice ----

struct SliceArgs {
  fs::path coco, images, out;
  std::string name = "sliced";
  std::optional<int> size, width, height;
  std::optional<double> overlap, overlap_w, overlap_h, min_area_ratio;
  bool yolo = false, ignore_negative = false, overwrite = false;
};

CLI::App* AddSlice(CLI::App& app, SliceArgs& a) {
  auto* sub = app.add_subcommand("slice", "SAHI-slice a COCO dataset (images + annotations)");
  sub->add_option("--coco", a.coco, "COCO detection JSON")->required();
  sub->add_option("--images", a.images, "folder the COCO file_names are relative to")->required();
  sub->add_option("--out", a.out, "output folder")->required();
  sub->add_option("--name", a.name, "writes <out>/<name>_coco.json")->capture_default_str();
  // The same ranges as the slicing option group's.
  sub->add_option("--size", a.size, "slice width and height, px (slicing.slice_*_px)")
      ->check(app::CountIn(16, 8192));
  sub->add_option("--width", a.width, "slice width, px")->check(app::CountIn(16, 8192));
  sub->add_option("--height", a.height, "slice height, px")->check(app::CountIn(16, 8192));
  sub->add_option("--overlap", a.overlap, "overlap ratio, both directions")
      ->check(app::NumberIn(0, 0.999));
  sub->add_option("--overlap-width", a.overlap_w, "overlap ratio along x")
      ->check(app::NumberIn(0, 0.999));
  sub->add_option("--overlap-height", a.overlap_h, "overlap ratio along y")
      ->check(app::NumberIn(0, 0.999));
  sub->add_option("--min-area-ratio", a.min_area_ratio, "keep crops with >= this share of the area")
      ->check(app::NumberIn(0, 1));
  sub->add_flag("--ignore-negative", a.ignore_negative, "drop slices without annotations");
  sub->add_flag("--yolo", a.yolo, "also write YOLO labels and data.yaml");
  sub->add_flag("--overwrite", a.overwrite, "allow a non-empty --out");
  return sub;
}

void AddSliceOverrides(const SliceArgs& a, Config& config) {
  if (a.size)
    config.AddOverrides({"slicing.slice_width_px=" + std::to_string(*a.size),
                         "slicing.slice_height_px=" + std::to_string(*a.size)});
  if (a.width) config.AddOverrides({"slicing.slice_width_px=" + std::to_string(*a.width)});
  if (a.height) config.AddOverrides({"slicing.slice_height_px=" + std::to_string(*a.height)});
  if (a.overlap)
    config.AddOverrides({"slicing.overlap_width_ratio=" + Fmt(*a.overlap),
                         "slicing.overlap_height_ratio=" + Fmt(*a.overlap)});
  if (a.overlap_w) config.AddOverrides({"slicing.overlap_width_ratio=" + Fmt(*a.overlap_w)});
  if (a.overlap_h) config.AddOverrides({"slicing.overlap_height_ratio=" + Fmt(*a.overlap_h)});
  if (a.min_area_ratio) config.AddOverrides({"slicing.min_area_ratio=" + Fmt(*a.min_area_ratio)});
  if (a.ignore_negative) config.AddOverrides({"slicing.ignore_negative_samples=true"});
}

void RunSlice(SliceArgs& a, Config& config, const Invocation& inv) {
  AddSliceOverrides(a, config);
  const auto options = config.Get(dataset::SlicingOptions::Table());
  config.CheckOverridesConsumed();
  // Bad and missing inputs are reported before anything is written (exit 3 / 4, not a per-image
  // problem).
  if (!fs::is_regular_file(a.coco)) ThrowMissingInput(a.coco, "--coco: a COCO JSON file");
  if (!fs::is_directory(a.images))
    ThrowMissingInput(a.images, "--images: the folder the COCO file_names are relative to");
  io::ValidateFileNameId(a.name, "the dataset name", "--name");
  const auto lock = app::LockOutput(a.out, inv.argc, inv.argv);
  // Written beside --out and moved in when complete: a failed slice leaves no COCO file.
  io::StagedOutputDir staged(a.out, a.overwrite, io::StagedOutputDir::Commit::kReplaceEntries);
  const auto s = dataset::SliceCocoFiles(a.coco, a.images, staged.path(), a.name, options, a.yolo,
                                         staged.target());
  app::WriteConfigUsed(staged.path() / "config_used.json", config, inv.argc, inv.argv,
                       {{"coco", a.coco.string()}, {"images", a.images.string()}});
  staged.CommitToTarget();
  PrintSlice(s, a.out);
}

// detect: a DNN detector over a COCO set's images, as COCO results for fungraph-eval coco (Table
// I).
struct DetectArgs {
  fs::path coco, images, model, weights, classes, out;
  bool sahi = false, overwrite = false;
};

CLI::App* AddDetect(CLI::App& app, DetectArgs& a) {
  auto* sub = app.add_subcommand(
      "detect", "Run a DNN detector over a COCO set's images; write COCO results (Table I)");
  sub->add_option("--coco", a.coco, "COCO detection JSON (its images and categories)")->required();
  sub->add_option("--images", a.images, "folder the COCO file_names are relative to")->required();
  sub->add_option("--model", a.model, "X.onnx, or X.cfg (Darknet, with --weights)")->required();
  sub->add_option("--weights", a.weights, "X.weights of a Darknet model");
  sub->add_option("--classes", a.classes, "class names, one per line; matched to the categories")
      ->required();
  sub->add_option("--out", a.out, "COCO results JSON (flat list) to write")->required();
  sub->add_flag("--sahi", a.sahi, "SAHI-sliced inference on the slicing grid (dnn.sahi=true)");
  sub->add_flag("--overwrite", a.overwrite, "replace an existing --out");
  return sub;
}

void RunDetect(DetectArgs& a, Config& config, const Invocation& inv) {
  if (a.sahi) config.AddOverrides({"dnn.sahi=true"});
  const auto dnn = config.Get(detect::DnnOptions::Table());
  const auto slicing = config.Get(dataset::SlicingOptions::Table());
  config.CheckOverridesConsumed();
  if (!fs::is_regular_file(a.coco)) ThrowMissingInput(a.coco, "--coco: a COCO JSON file");
  if (!fs::is_directory(a.images))
    ThrowMissingInput(a.images, "--images: the folder the COCO file_names are relative to");
  if (fs::exists(a.out) && !a.overwrite)
    throw Error(ErrorKind::kOutput, a.out.string(), "the results file exists", "",
                "--overwrite to replace it");
  const auto lock = app::LockOutput(a.out, inv.argc, inv.argv);
  const io::CocoDataset gt = io::ReadCoco(a.coco);
  const detect::DnnDetector detector(a.model, a.weights, a.classes, dnn, slicing);
  const auto r = detect::DetectCocoImages(detector, gt, a.coco.string(), a.images);
  io::WriteCocoResults(a.out, r.results);
  fs::path used = a.out;
  used.replace_extension(".config_used.json");
  app::WriteConfigUsed(used, config, inv.argc, inv.argv,
                       {{"coco", a.coco.string()},
                        {"images", a.images.string()},
                        {"model", a.model.string()},
                        {"classes", a.classes.string()},
                        {"detector", detector.name()}});
  std::cout << "detect: " << r.images << " images, " << r.results.size() << " detections, "
            << std::fixed << std::setprecision(1) << r.detector_ms_per_image
            << " ms per image in the detector -> " << a.out.string() << "\n";
}

struct Subcommand {
  CLI::App* app;
  std::function<void(Config&)> run;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Make 2D functional-element detection datasets (COCO, YOLO, SAHI slices)",
               "fungraph-dataset"};
  app.require_subcommand(1);
  app.fallthrough();  // common flags (--config, --set, --threads) after the subcommand too
  app::CommonFlags flags;
  app::AddCommonFlags(app, flags);

  const Invocation inv{argc, argv};
  ProjectArgs project;
  MergeArgs merge;
  SliceArgs slice;
  DetectArgs detect_args;
  const std::vector<Subcommand> subcommands = {
      {AddProject(app, project), [&](Config& c) { RunProject(project, c, inv); }},
      {AddMerge(app, merge), [&](Config& c) { RunMerge(merge, c, inv); }},
      {AddSlice(app, slice), [&](Config& c) { RunSlice(slice, c, inv); }},
      {AddDetect(app, detect_args), [&](Config& c) { RunDetect(detect_args, c, inv); }},
  };

  return app::Run(app, argc, argv, [&] {
    Config config = app::LoadConfig(flags);
    const auto guard = app::LimitThreads(flags.threads);
    for (const Subcommand& s : subcommands)
      if (*s.app) s.run(config);
  });
}
