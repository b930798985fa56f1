#include "fungraph/io/sequence.h"

#include "fungraph/io/image.h"

namespace fungraph::io {

FrameListSequence::FrameListSequence(std::string name, std::vector<FrameInfo> frames,
                                     std::vector<SkippedFrame> skipped, DepthFormat depth_format)
    : name_(std::move(name)),
      frames_(std::move(frames)),
      skipped_(std::move(skipped)),
      depth_format_(depth_format) {}

Frame FrameListSequence::Load(size_t frame_idx) const {
  Frame frame;
  frame.info = frames_.at(frame_idx);
  frame.rgb = ReadColorImage(frame.info.rgb_path);
  DepthReadOptions options;
  options.metres_per_unit = depth_format_.metres_per_unit;
  options.invalid_65535 = depth_format_.invalid_65535;
  frame.depth_m = ReadDepthPng(frame.info.depth_path, options);
  return frame;
}

}  // namespace fungraph::io
