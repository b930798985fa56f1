#include "fungraph/detect/file_source.h"

#include <fstream>
#include <unordered_set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph::detect {

FileDetectionSource::FileDetectionSource(std::filesystem::path path) : path_(std::move(path)) {
  std::ifstream in(path_, std::ios::binary);
  if (!in || std::filesystem::is_directory(path_)) ThrowMissingInput(path_);
  std::string text;
  size_t line_no = 0;
  bool have_header = false;
  size_t feature_dim = 0;
  while (std::getline(in, text)) {
    ++line_no;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path_.string() + ":" + std::to_string(line_no);
    nlohmann::json j = ParseJsonText(text, where);
    if (!have_header) {
      header_ = HeaderFromJson(j, where);
      have_header = true;
      continue;
    }
    // Full validation now (masks decoded and counted), so errors surface before any work.
    const FrameDetections frame = FrameFromJson(j, where, /*decode_masks=*/false);
    for (const Detection& d : frame.detections) {
      if (d.feature.empty()) continue;
      if (feature_dim == 0) feature_dim = d.feature.size();
      if (d.feature.size() != feature_dim)
        ThrowBadInput(where, "feature length differs from earlier detections",
                      std::to_string(d.feature.size()), "expected " + std::to_string(feature_dim));
    }
    if (lines_.count(frame.frame_id)) ThrowBadInput(where, "duplicate frame_id", frame.frame_id);
    frame_order_.push_back(frame.frame_id);
    lines_.emplace(frame.frame_id, Line{line_no, std::move(j)});
  }
  if (!have_header)
    ThrowBadInput(path_, "empty detections file: no header line", "",
                  "expected {\"format\": \"fungraph-detections\", \"version\": 1}");
}

FrameDetections FileDetectionSource::Detect(const Frame& frame, size_t /*frame_idx*/) const {
  const std::string& id = frame.info.frame_id;
  const int width = frame.rgb.empty() ? frame.info.intrinsics.width : frame.rgb.cols;
  const int height = frame.rgb.empty() ? frame.info.intrinsics.height : frame.rgb.rows;
  const auto it = lines_.find(id);
  if (it == lines_.end()) {
    FrameDetections empty;
    empty.frame_id = id;
    empty.image_width = width;
    empty.image_height = height;
    return empty;
  }
  const std::string where = path_.string() + ":" + std::to_string(it->second.line_no);
  FrameDetections out = FrameFromJson(it->second.json, where, /*decode_masks=*/true);
  if (out.image_width != width || out.image_height != height)
    ThrowBadInput(where, "image size of frame " + id + " differs from the sequence's",
                  std::to_string(out.image_width) + "x" + std::to_string(out.image_height),
                  "the frame is " + std::to_string(width) + "x" + std::to_string(height) +
                      " (detections written for another stream?)");
  return out;
}

void FileDetectionSource::CheckFrames(const std::vector<std::string>& frame_ids) const {
  const std::unordered_set<std::string> known(frame_ids.begin(), frame_ids.end());
  size_t unknown = 0;
  std::string first;
  for (const std::string& id : frame_order_)
    if (!known.count(id) && unknown++ == 0) first = id;
  if (unknown > 0)
    ThrowBadInput(path_.string() + ":" + std::to_string(lines_.at(first).line_no),
                  "detections for a frame that is not in the sequence", first,
                  std::to_string(unknown) + " of " + std::to_string(frame_order_.size()) +
                      " frames unknown (file written for another video, stream or stride?)");
}

}  // namespace fungraph::detect
