#include "fungraph/detect/paired_source.h"

#include <string>
#include <utility>

#include "fungraph/core/error.h"

namespace fungraph::detect {

std::string PairedSource::name() const {
  return "elements=" + elements_->name() + "+objects=" + objects_->name();
}

FrameDetections PairedSource::Detect(const Frame& frame, size_t frame_idx) const {
  FrameDetections elements = elements_->Detect(frame, frame_idx);
  FrameDetections objects = objects_->Detect(frame, frame_idx);
  if (elements.image_width != objects.image_width || elements.image_height != objects.image_height)
    throw Error(ErrorKind::kBadInput, {}, "the paired detectors disagree on the image size",
                std::to_string(elements.image_width) + "x" + std::to_string(elements.image_height) +
                    " (" + elements_->name() + ") vs " + std::to_string(objects.image_width) + "x" +
                    std::to_string(objects.image_height) + " (" + objects_->name() + ")",
                "detections of one frame, frame " + frame.info.frame_id);
  FrameDetections out;
  out.frame_id = frame.info.frame_id;
  out.image_width = elements.image_width;
  out.image_height = elements.image_height;
  for (auto& d : objects.detections)
    if (d.kind == DetectionKind::kObject) out.detections.push_back(std::move(d));
  for (auto& d : elements.detections)
    if (d.kind == DetectionKind::kElement) out.detections.push_back(std::move(d));
  return out;
}

void PairedSource::CheckFrames(const std::vector<std::string>& frame_ids) const {
  elements_->CheckFrames(frame_ids);
  objects_->CheckFrames(frame_ids);
}

}  // namespace fungraph::detect
