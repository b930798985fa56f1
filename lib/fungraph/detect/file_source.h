#pragma once
// DetectionSource over a detections file (docs/detections.md). The whole file is validated when
// the source is opened; masks are kept RLE-compressed and decoded per Detect() call, so memory
// stays proportional to the file size, not to (frames x detections x image size).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>

#include "fungraph/detect/detections_io.h"
#include "fungraph/detect/source.h"

namespace fungraph::detect {

class FileDetectionSource : public DetectionSource {
 public:
  // Throws kMissingInput / kBadInput (see ReadDetectionsFile).
  explicit FileDetectionSource(std::filesystem::path path);

  std::string name() const override { return "file:" + path_.string(); }
  // Frames absent from the file have no detections. Throws kBadInput when the file's image size
  // for the frame differs from the frame's (rgb if loaded, else its intrinsics).
  FrameDetections Detect(const Frame& frame, size_t frame_idx) const override;
  // Throws kBadInput naming the first file frame id that is not in `frame_ids`.
  void CheckFrames(const std::vector<std::string>& frame_ids) const override;
  bool NeedsPixels() const override { return false; }

  const DetectionsHeader& header() const { return header_; }
  const std::filesystem::path& path() const { return path_; }
  size_t frame_count() const { return lines_.size(); }

 private:
  struct Line {
    size_t line_no = 0;
    nlohmann::json json;
  };
  std::filesystem::path path_;
  DetectionsHeader header_;
  std::vector<std::string> frame_order_;  // file order, for error messages
  std::unordered_map<std::string, Line> lines_;
};

}  // namespace fungraph::detect
