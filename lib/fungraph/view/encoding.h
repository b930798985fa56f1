#pragma once
// The compact binary encoding of point blocks inside a fungraph-view HTML file
// (docs/cli/view.md, "Encoding"): positions quantised to uint16 per axis over the block's
// axis-aligned box, little-endian, then optional uint8 sRGB colours; base64 in the page.
// 6 bytes a point (9 with colour) instead of 24 + 3 for double positions; the step is the box
// extent / 65535 (0.15 mm over a 10 m room).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fungraph/core/scene_types.h"

namespace fungraph::view {

struct PointBlock {
  size_t count = 0;
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero();  // in the frame of the input positions
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Zero();
  bool has_colors = false;
  std::vector<uint8_t> bytes;  // count x 3 uint16 LE, then count x 3 uint8 when has_colors
};

// Quantises `positions_m` over their bounding box. `colors` is empty or one per position.
PointBlock EncodePointBlock(const std::vector<Eigen::Vector3d>& positions_m,
                            const std::vector<Rgb8>& colors = {});
// Position `idx` of a block, decoded exactly as the viewer does (tests, round trips).
Eigen::Vector3d DecodePosition(const PointBlock& block, size_t idx);

// `keep` indices spread evenly over [0, total) (all of them when keep >= total), increasing;
// deterministic, so the same inputs give the same file.
std::vector<size_t> EvenSubsample(size_t total, size_t keep);

// RFC 4648 base64 with padding, no line breaks.
std::string Base64Encode(const std::vector<uint8_t>& bytes);

}  // namespace fungraph::view
