// fungraph-dataset: 2D detector training sets from SceneFun3D's 3D functional-element annotations
// (FunGraph Sec. III-B), and SAHI slicing of any COCO dataset (docs/cli/dataset.md).
//
//   fungraph-dataset project --scenes ROOT --out DIR [--shard K/N] [--visits ID,...]
//   fungraph-dataset merge --out DIR
//   fungraph-dataset slice --coco FILE --images DIR --out DIR [--size 640] [--overlap 0.2]

#include <filesystem>
#include <iostream>

#include "app_common.h"
#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/dataset/builder.h"
#include "fungraph/dataset/dataset_io.h"
#include "fungraph/dataset/slicing.h"
#include "fungraph/io/output_dir.h"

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

void PrintMerge(const dataset::MergeSummary& m, const fs::path& out) {
  for (const auto& [split, n] : m.images_per_split)
    LogInfo(split, ": ", n, " images (", m.background_per_split.at(split), " background), ",
            m.annotations_per_split.at(split), " annotations");
  if (!m.failed_scenes.empty())
    LogWarn(m.failed_scenes.size(), " scene(s) failed; see problems.json");
  if (m.problems > 0)
    LogWarn(m.problems, " problem(s) reported in ", (out / "problems.json").string());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Make 2D functional-element detection datasets (COCO, YOLO, SAHI slices)",
               "fungraph-dataset"};
  app.require_subcommand(1);
  app.fallthrough();  // common flags (--config, --set, --threads) after the subcommand too
  app::CommonFlags flags;
  app::AddCommonFlags(app, flags);

  // project
  auto* project =
      app.add_subcommand("project", "Project annotations into frames and build the dataset");
  dataset::SceneStageOptions stage;
  std::string shard, split_lists, image_mode, masks;
  std::vector<std::string> visits;
  bool all_classes = false, no_merge = false;
  project
      ->add_option("--scenes", stage.scenes_root,
                   "folder of SceneFun3D visits (<root>/<visit_id>/)")
      ->required();
  project->add_option("--out", stage.out_dir, "output folder (re-running resumes it)")->required();
  project->add_option("--visits", visits, "only these visit ids (comma-separated)")->delimiter(',');
  project->add_option("--shard", shard, "K/N: process the visits with index % N == K, no merge");
  project->add_option("--split-lists", split_lists,
                      "official split lists folder (sets dataset.split=official)");
  project->add_flag("--all-classes", all_classes, "all nine classes (keeps plug_in and unplug)");
  project->add_option("--images", image_mode, "symlink, copy or reencode (dataset.image_mode)");
  project->add_option("--masks", masks, "none, polygon or rle (dataset.masks)");
  project->add_flag("--no-merge", no_merge, "only the scene stage; run `merge` later");

  // merge
  auto* merge = app.add_subcommand("merge", "Combine scene results (all shards) into the dataset");
  fs::path merge_out;
  merge->add_option("--out", merge_out, "the folder the project shards wrote")->required();
  merge->add_option("--split-lists", split_lists, "official split lists folder");
  merge->add_flag("--all-classes", all_classes, "all nine classes (must match the scene stage)");
  merge->add_option("--images", image_mode, "symlink, copy or reencode (dataset.image_mode)");

  // slice
  auto* slice = app.add_subcommand("slice", "SAHI-slice a COCO dataset (images + annotations)");
  fs::path coco_path, images_dir, slice_out;
  std::string name = "sliced";
  std::optional<int> size, width, height;
  std::optional<double> overlap, overlap_w, overlap_h, min_area_ratio;
  bool yolo = false, ignore_negative = false, overwrite = false;
  slice->add_option("--coco", coco_path, "COCO detection JSON")->required();
  slice->add_option("--images", images_dir, "folder the COCO file_names are relative to")
      ->required();
  slice->add_option("--out", slice_out, "output folder")->required();
  slice->add_option("--name", name, "writes <out>/<name>_coco.json")->capture_default_str();
  // The same ranges as the slicing option group's.
  slice->add_option("--size", size, "slice width and height, px (slicing.slice_*_px)")
      ->check(app::CountIn(16, 8192));
  slice->add_option("--width", width, "slice width, px")->check(app::CountIn(16, 8192));
  slice->add_option("--height", height, "slice height, px")->check(app::CountIn(16, 8192));
  slice->add_option("--overlap", overlap, "overlap ratio, both directions")
      ->check(app::NumberIn(0, 0.999));
  slice->add_option("--overlap-width", overlap_w, "overlap ratio along x")
      ->check(app::NumberIn(0, 0.999));
  slice->add_option("--overlap-height", overlap_h, "overlap ratio along y")
      ->check(app::NumberIn(0, 0.999));
  slice->add_option("--min-area-ratio", min_area_ratio, "keep crops with >= this share of the area")
      ->check(app::NumberIn(0, 1));
  slice->add_flag("--ignore-negative", ignore_negative, "drop slices without annotations");
  slice->add_flag("--yolo", yolo, "also write YOLO labels and data.yaml");
  slice->add_flag("--overwrite", overwrite, "allow a non-empty --out");

  return app::Run(app, argc, argv, [&] {
    Config config = app::LoadConfig(flags);
    const auto guard = app::LimitThreads(flags.threads);
    if (all_classes)
      config.AddOverrides({"dataset.classes=" + ClassList(dataset::AllClassNames())});
    if (!split_lists.empty())
      config.AddOverrides({"dataset.split=official", "dataset.split_lists_dir=" + split_lists});
    if (!image_mode.empty()) config.AddOverrides({"dataset.image_mode=" + image_mode});
    if (!masks.empty()) config.AddOverrides({"dataset.masks=" + masks});

    if (*project) {
      const auto projection = config.Get(dataset::ProjectionOptions::Table());
      const auto options = config.Get(dataset::DatasetOptions::Table());
      config.CheckOverridesConsumed();
      if (!shard.empty()) {
        const auto slash = shard.find('/');
        try {
          if (slash == std::string::npos) throw std::invalid_argument(shard);
          stage.shard_index = std::stoi(shard.substr(0, slash));
          stage.shard_count = std::stoi(shard.substr(slash + 1));
        } catch (const std::exception&) {
          throw Error(ErrorKind::kUsage, {}, "malformed --shard", shard, "expected K/N, e.g. 3/16");
        }
      }
      stage.visit_ids = visits;
      CheckOutDir(stage.out_dir);
      // Shards of one dataset write one --out at once: each locks only its own shard.
      const auto lock = app::LockOutput(
          stage.shard_count > 1 ? stage.out_dir / ("shard-" + std::to_string(stage.shard_index) +
                                                   "-of-" + std::to_string(stage.shard_count))
                                : stage.out_dir,
          argc, argv);
      const auto s = dataset::RunSceneStage(stage, projection, options);
      LogInfo("scenes: ", s.processed.size(), " processed, ", s.skipped_finished.size(),
              " already finished, ", s.failed.size(), " failed");
      const auto write_config_used = [&] {
        app::WriteConfigUsed(stage.out_dir / "config_used.json", config, argc, argv,
                             {{"scenes", stage.scenes_root.string()}, {"shard", shard}});
      };
      if (stage.shard_count > 1 || no_merge) {
        write_config_used();
        LogInfo("scene stage done; run `fungraph-dataset merge --out ", stage.out_dir.string(),
                "` once every shard has finished");
        return;
      }
      // config_used.json only beside a finished dataset: a failed merge leaves the scene stage's
      // results (resumable) and no sign of a finished run.
      PrintMerge(dataset::MergeDataset(stage.out_dir, options), stage.out_dir);
      write_config_used();
    } else if (*merge) {
      const auto options = config.Get(dataset::DatasetOptions::Table());
      config.CheckOverridesConsumed();
      const auto lock = app::LockOutput(merge_out, argc, argv);
      PrintMerge(dataset::MergeDataset(merge_out, options), merge_out);
      app::WriteConfigUsed(merge_out / "config_used_merge.json", config, argc, argv,
                           {{"out", merge_out.string()}});
    } else {
      if (size)
        config.AddOverrides({"slicing.slice_width_px=" + std::to_string(*size),
                             "slicing.slice_height_px=" + std::to_string(*size)});
      if (width) config.AddOverrides({"slicing.slice_width_px=" + std::to_string(*width)});
      if (height) config.AddOverrides({"slicing.slice_height_px=" + std::to_string(*height)});
      if (overlap)
        config.AddOverrides({"slicing.overlap_width_ratio=" + Fmt(*overlap),
                             "slicing.overlap_height_ratio=" + Fmt(*overlap)});
      if (overlap_w) config.AddOverrides({"slicing.overlap_width_ratio=" + Fmt(*overlap_w)});
      if (overlap_h) config.AddOverrides({"slicing.overlap_height_ratio=" + Fmt(*overlap_h)});
      if (min_area_ratio) config.AddOverrides({"slicing.min_area_ratio=" + Fmt(*min_area_ratio)});
      if (ignore_negative) config.AddOverrides({"slicing.ignore_negative_samples=true"});
      const auto options = config.Get(dataset::SlicingOptions::Table());
      config.CheckOverridesConsumed();
      // Missing inputs are reported before anything is written (exit 4, not a per-image problem).
      if (!fs::is_regular_file(coco_path)) ThrowMissingInput(coco_path, "--coco: a COCO JSON file");
      if (!fs::is_directory(images_dir))
        ThrowMissingInput(images_dir, "--images: the folder the COCO file_names are relative to");
      const auto lock = app::LockOutput(slice_out, argc, argv);
      // Written beside --out and moved in when complete: a failed slice leaves no COCO file.
      io::StagedOutputDir staged(slice_out, overwrite,
                                 io::StagedOutputDir::Commit::kReplaceEntries);
      const auto s = dataset::SliceCocoFiles(coco_path, images_dir, staged.path(), name, options,
                                             yolo, staged.target());
      app::WriteConfigUsed(staged.path() / "config_used.json", config, argc, argv,
                           {{"coco", coco_path.string()}, {"images", images_dir.string()}});
      staged.CommitToTarget();
      LogInfo(s.images_in, " images -> ", s.slices, " slices, ", s.annotations, " annotations");
      if (!s.problems.empty())
        LogWarn(s.problems.size(), " problem(s); see ", (slice_out / "problems.json").string());
    }
  });
}
