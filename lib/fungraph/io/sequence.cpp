#include "fungraph/io/sequence.h"

#include "fungraph/core/error.h"
#include "fungraph/io/image.h"

namespace fungraph::io {

FrameListSequence::FrameListSequence(std::string name, std::vector<FrameInfo> frames,
                                     std::vector<SkippedFrame> skipped, DepthFormat depth_format,
                                     std::vector<std::string> intrinsics_paths)
    : name_(std::move(name)),
      frames_(std::move(frames)),
      skipped_(std::move(skipped)),
      depth_format_(depth_format),
      intrinsics_paths_(std::move(intrinsics_paths)) {}

Frame FrameListSequence::Load(size_t frame_idx) const {
  Frame frame;
  frame.info = frames_.at(frame_idx);
  frame.rgb = ReadColorImage(frame.info.rgb_path);
  const PinholeIntrinsics& k = frame.info.intrinsics;
  if (frame.rgb.cols != k.width || frame.rgb.rows != k.height) {
    const std::string from = frame_idx < intrinsics_paths_.size()
                                 ? intrinsics_paths_[frame_idx]
                                 : std::string("the sequence's intrinsics");
    ThrowBadInput(frame.info.rgb_path, "image size differs from its intrinsics in " + from,
                  "image " + std::to_string(frame.rgb.cols) + "x" + std::to_string(frame.rgb.rows) +
                      ", intrinsics " + std::to_string(k.width) + "x" + std::to_string(k.height),
                  "every frame of a video must have the size its intrinsics give");
  }
  DepthReadOptions options;
  options.metres_per_unit = depth_format_.metres_per_unit;
  options.invalid_65535 = depth_format_.invalid_65535;
  frame.depth_m = ReadDepthPng(frame.info.depth_path, options);
  return frame;
}

}  // namespace fungraph::io
