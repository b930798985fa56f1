#include "fungraph/detect/recording_source.h"

#include "fungraph/core/json_parse.h"
#include "fungraph/io/files.h"

namespace fungraph::detect {

FrameDetections RecordingSource::Detect(const Frame& frame, size_t frame_idx) const {
  FrameDetections out = inner_.Detect(frame, frame_idx);
  nlohmann::json line = FrameToJson(out, inner_.name());
  const std::lock_guard<std::mutex> lock(mutex_);
  frames_[frame_idx] = std::move(line);
  return out;
}

size_t RecordingSource::frame_count() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return frames_.size();
}

DetectionsFile RecordingSource::Recorded(DetectionsHeader header) const {
  DetectionsFile file;
  file.header = std::move(header);
  const std::lock_guard<std::mutex> lock(mutex_);
  file.frames.reserve(frames_.size());
  for (const auto& [idx, line] : frames_)
    file.frames.push_back(FrameFromJson(line, "recorded frame " + std::to_string(idx)));
  return file;
}

void RecordingSource::Write(const std::filesystem::path& path,
                            const DetectionsHeader& header) const {
  std::string text = DumpJson(HeaderToJson(header)) + "\n";
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [idx, line] : frames_) text += DumpJson(line) + "\n";
  }
  io::WriteTextAtomically(path, text);
}

}  // namespace fungraph::detect
