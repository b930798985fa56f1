#include "fungraph/view/encoding.h"

#include <algorithm>
#include <cmath>

namespace fungraph::view {
namespace {

constexpr double kQuantMax = 65535.0;

uint16_t Quantise(double value, double lo, double hi) {
  if (hi <= lo) return 0;
  const double q = std::round((value - lo) / (hi - lo) * kQuantMax);
  return static_cast<uint16_t>(std::clamp(q, 0.0, kQuantMax));
}

void AppendUint16Le(std::vector<uint8_t>& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v & 0xff));
  out.push_back(static_cast<uint8_t>(v >> 8));
}

}  // namespace

PointBlock EncodePointBlock(const std::vector<Eigen::Vector3d>& positions_m,
                            const std::vector<Rgb8>& colors) {
  PointBlock block;
  block.count = positions_m.size();
  block.has_colors = !colors.empty();
  if (positions_m.empty()) return block;
  block.box_min_m = positions_m.front();
  block.box_max_m = positions_m.front();
  for (const auto& p : positions_m) {
    block.box_min_m = block.box_min_m.cwiseMin(p);
    block.box_max_m = block.box_max_m.cwiseMax(p);
  }
  block.bytes.reserve(block.count * (block.has_colors ? 9 : 6));
  for (const auto& p : positions_m) {
    for (int k = 0; k < 3; ++k)
      AppendUint16Le(block.bytes, Quantise(p[k], block.box_min_m[k], block.box_max_m[k]));
  }
  for (const auto& c : colors) block.bytes.insert(block.bytes.end(), c.begin(), c.end());
  return block;
}

Eigen::Vector3d DecodePosition(const PointBlock& block, size_t idx) {
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    const size_t at = 6 * idx + 2 * k;
    const uint16_t q = static_cast<uint16_t>(block.bytes[at] | (block.bytes[at + 1] << 8));
    p[k] = block.box_min_m[k] + q * ((block.box_max_m[k] - block.box_min_m[k]) / kQuantMax);
  }
  return p;
}

std::vector<size_t> EvenSubsample(size_t total, size_t keep) {
  keep = std::min(keep, total);
  std::vector<size_t> idx(keep);
  // floor(i * total / keep), strictly increasing for keep <= total; split as total = q * keep + r
  // so that no product overflows.
  const size_t q = keep ? total / keep : 0, r = keep ? total % keep : 0;
  for (size_t i = 0; i < keep; ++i) idx[i] = i * q + (i * r) / keep;
  return idx;
}

std::string Base64Encode(const std::vector<uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int s = 18; s >= 0; s -= 6) out.push_back(kAlphabet[(v >> s) & 63]);
  }
  const size_t rest = bytes.size() - i;
  if (rest > 0) {
    const uint32_t v = (bytes[i] << 16) | (rest == 2 ? bytes[i + 1] << 8 : 0);
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

}  // namespace fungraph::view
