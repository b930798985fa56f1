#pragma once
// fungraph-synth's library entry point: a complete synthetic scene written file for file in the
// SceneFun3D v0.2 layout (FORMATS.md §1-2) plus a separate ground-truth folder
// (<visit>/synthetic_gt/, io/synthetic_gt.h). Same options and seed => byte-identical files,
// whatever the number of threads.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

#include "fungraph/core/options.h"

namespace fungraph::synth {

// Options group "synth". Integer fields set to -1 and empty strings take the preset's default
// (PresetDefaults); everything else is used as given.
struct SynthOptions {
  std::string preset = "tiny";
  uint64_t seed = 7;
  std::string visit_id = "900001";  // 6 digits; video ids are visit_id + 2 digits
  int frames = -1;                  // hires frames per video (10 FPS); -1: preset default
  std::string size = "";            // hires "WxH" of a landscape video, e.g. "1920x1440"
  int videos = -1;                  // videos per visit; -1: preset default
  int left_videos = -1;             // the last N videos have sky direction Left (portrait)
  double fps = 10.0;                // hires frame rate
  bool lowres = true;               // ARKit lowres assets (256x192 RGB-D, lowres_poses.traj)
  double lowres_fps = 60.0;
  double lowres_depth_noise = 0.01;       // ARKit depth noise, 1 sigma per metre of depth
  bool instance_images = true;            // synthetic_gt/<video>/instances/*.png
  double pose_noise_deg = 0.0;            // hires pose drift (rotation amplitude)
  double pose_noise_m = 0.0;              // hires pose drift (translation amplitude)
  double depth_noise_m = 0.0;             // hires depth noise, 1 sigma
  double scan_spacing_m = -1;             // laser-scan grid spacing; -1: preset default (5 mm)
  double element_scan_spacing_m = 0.005;  // spacing on functional elements (never coarser)
  double scan_noise_m = 0.001;            // laser range noise, 1 sigma
  int jpeg_quality = 92;

  static const OptionTable<SynthOptions>& Table();
};

// Options with preset defaults filled in and all checks done (throws kConfig naming the option,
// the value and what is expected: unknown preset, frames <= 0, malformed or odd size, ...).
struct ResolvedSynthOptions {
  SynthOptions options;
  int frames = 0, width = 0, height = 0, videos = 0, left_videos = 0;
  double scan_spacing_m = 0.005;
};
ResolvedSynthOptions ResolveSynthOptions(const SynthOptions& options);

// Writes root/<visit_id>/... and returns that folder. If it exists and is not empty: throws a
// kOutput Error unless `overwrite`; with `overwrite` a previous synthetic scene there (one with
// synthetic_gt/ground_truth.json) is replaced, anything else is refused. The scene is written
// under a staging name and moved into place last (io::StagedOutputDir), after
// `before_commit(staged_visit_dir)`, so a failed run leaves the previous state.
std::filesystem::path GenerateScene(
    const SynthOptions& options, const std::filesystem::path& root, bool overwrite = false,
    const std::function<void(const std::filesystem::path&)>& before_commit = {});

}  // namespace fungraph::synth
