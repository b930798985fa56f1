#include "fungraph/io/rle.h"

#include "fungraph/core/error.h"
#include "fungraph/io/parse_util.h"

namespace fungraph::io {
namespace {

// Parses "start length" pairs (start 1-based) and calls emit(first_idx0, length) per run.
template <typename Emit>
void ParseRuns(std::string_view text, size_t vertex_count, const std::string& source, Emit&& emit) {
  const auto tokens = detail::SplitWhitespace(text);
  if (tokens.size() % 2 != 0)
    ThrowBadInput(source, "RLE mask has an odd number of values (expected 'start length' pairs)",
                  std::to_string(tokens.size()) + " values");
  uint64_t previous_end = 0;  // 0-based exclusive end of the previous run
  for (size_t i = 0; i < tokens.size(); i += 2) {
    const auto start = detail::ParseInt(tokens[i]);
    const auto length = detail::ParseInt(tokens[i + 1]);
    if (!start) ThrowBadInput(source, "RLE start is not an integer", detail::Shorten(tokens[i]));
    if (!length)
      ThrowBadInput(source, "RLE length is not an integer", detail::Shorten(tokens[i + 1]));
    if (*start < 1)
      ThrowBadInput(source, "RLE start must be >= 1 (starts are 1-based)", std::string(tokens[i]));
    if (*length < 1) ThrowBadInput(source, "RLE length must be >= 1", std::string(tokens[i + 1]));
    const uint64_t first = static_cast<uint64_t>(*start) - 1;
    const uint64_t end = first + static_cast<uint64_t>(*length);
    if (first < previous_end)
      ThrowBadInput(source, "RLE runs overlap or are not in increasing order",
                    std::string(tokens[i]) + " " + std::string(tokens[i + 1]));
    if (end > vertex_count)
      ThrowBadInput(source,
                    "RLE run goes beyond the scan's vertex count " + std::to_string(vertex_count),
                    std::string(tokens[i]) + " " + std::string(tokens[i + 1]));
    emit(static_cast<size_t>(first), static_cast<size_t>(*length));
    previous_end = end;
  }
}

}  // namespace

std::string EncodeRle(const std::vector<uint8_t>& mask) {
  std::string out;
  size_t i = 0;
  const size_t n = mask.size();
  while (i < n) {
    if (!mask[i]) {
      ++i;
      continue;
    }
    const size_t start = i;
    while (i < n && mask[i]) ++i;
    if (!out.empty()) out += ' ';
    out += std::to_string(start + 1);
    out += ' ';
    out += std::to_string(i - start);
  }
  return out;
}

std::vector<uint8_t> DecodeRle(std::string_view text, size_t vertex_count,
                               const std::string& source) {
  std::vector<uint8_t> mask(vertex_count, 0);
  ParseRuns(text, vertex_count, source, [&](size_t first, size_t length) {
    std::fill(mask.begin() + first, mask.begin() + first + length, uint8_t{1});
  });
  return mask;
}

std::vector<uint32_t> DecodeRleIndices(std::string_view text, size_t vertex_count,
                                       const std::string& source) {
  std::vector<uint32_t> indices;
  ParseRuns(text, vertex_count, source, [&](size_t first, size_t length) {
    for (size_t k = 0; k < length; ++k) indices.push_back(static_cast<uint32_t>(first + k));
  });
  return indices;
}

}  // namespace fungraph::io
