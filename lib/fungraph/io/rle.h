#pragma once
// SceneFun3D run-length encoding of a per-vertex binary mask: "start length" pairs, start 1-based,
// single spaces, one line; an empty mask is an empty line (FORMATS.md §4).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace fungraph::io {

std::string EncodeRle(const std::vector<uint8_t>& mask);
// Throws kBadInput naming `source` for malformed numbers, odd counts, zero starts, overlaps or
// runs beyond `vertex_count`.
std::vector<uint8_t> DecodeRle(std::string_view text, size_t vertex_count, const std::string& source);
// Decoded straight to sorted vertex indices (cheap for sparse masks).
std::vector<uint32_t> DecodeRleIndices(std::string_view text, size_t vertex_count,
                                       const std::string& source);

}  // namespace fungraph::io
