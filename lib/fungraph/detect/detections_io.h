#pragma once
// The detections file: the bridge between any detector (e.g. scripts/detect_gpu.py on a GPU
// machine) and fungraph-build. JSON Lines, one header line then one line per frame; format in
// docs/detections.md:
//   {"format": "fungraph-detections", "version": 1, "producer": "...", ...}
//   {"frame_id": "3081.960", "image_width": 1920, "image_height": 1440, "detections": [
//      {"kind": "object"|"element", "label": "cabinet", "affordance": "hook_pull" (elements),
//       "score": 0.91, "box": [x_min, y_min, x_max, y_max],
//       "mask": {"size": [h, w], "counts": "<COCO compressed RLE>"}, "feature": [f0, f1, ...]}]}
// "box" uses pixel edges (pixel c covers [c, c + 1), like COCO and ultralytics' xyxy); in memory
// Detection::box_px has pixel centres at integers (docs/conventions.md), i.e. file - 0.5.
// mask and feature are optional; "affordance" defaults to the label when the label is an
// affordance name.

#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fungraph/core/detection.h"

namespace fungraph::detect {

inline constexpr const char* kDetectionsFormat = "fungraph-detections";
inline constexpr int kDetectionsVersion = 1;

struct DetectionsHeader {
  std::string producer;  // free text: which detector wrote the file
  // Every other header key, kept as read (e.g. "video", "models"); never "format"/"version".
  nlohmann::json extra = nlohmann::json::object();
};

struct DetectionsFile {
  DetectionsHeader header;
  std::vector<FrameDetections> frames;  // file order; masks decoded
};

// One frame line <-> FrameDetections. `where` names the file and line in error messages.
// FrameFromJson checks everything the reader promises: frame_id a non-empty string, positive image
// size, known kind, non-empty label, finite score in [0, 1], a finite box with x_min < x_max and
// y_min < y_max inside [0, width] x [0, height] (file convention), a mask whose size is the image
// size and which covers at least one pixel, finite feature values, an affordance name that parses.
// With `decode_masks` false the masks are checked but left empty in the result.
FrameDetections FrameFromJson(const nlohmann::json& j, const std::string& where,
                              bool decode_masks = true);
nlohmann::json FrameToJson(const FrameDetections& frame, const std::string& where = {});
// Header line checks: an object, "format" == kDetectionsFormat, integer "version" ==
// kDetectionsVersion (other versions are refused naming the value).
DetectionsHeader HeaderFromJson(const nlohmann::json& j, const std::string& where);
nlohmann::json HeaderToJson(const DetectionsHeader& header);

// Reads a whole file. Besides the per-line checks: duplicate frame ids and features of differing
// lengths are errors. Throws kMissingInput when absent, kBadInput naming "<file>:<line>" and the
// value otherwise.
DetectionsFile ReadDetectionsFile(const std::filesystem::path& path);
DetectionsFile ParseDetections(std::istream& in, const std::string& source);
// Writes atomically (temporary name, then rename). Masks must be CV_8UC1 of the image size.
void WriteDetectionsFile(const std::filesystem::path& path, const DetectionsFile& file);

std::string DetectionKindName(DetectionKind kind);  // "object" | "element"

}  // namespace fungraph::detect
