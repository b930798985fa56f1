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
std::vector<uint8_t> DecodeRle(std::string_view text, size_t vertex_count,
                               const std::string& source);
// Decoded straight to sorted vertex indices (cheap for sparse masks).
std::vector<uint32_t> DecodeRleIndices(std::string_view text, size_t vertex_count,
                                       const std::string& source);

// What DecodeRleNumpy tolerated (each flag: at least one occurrence; `first_*`: the 0-based pair
// index of the first one).
struct RleLeniencies {
  bool odd_token = false;       // an odd trailing value, ignored
  bool start_below_1 = false;   // start <= 0: Python negative-index slice semantics
  bool length_below_1 = false;  // length <= 0: an empty run
  bool unsorted = false;        // a run starts before the previous one
  bool overlap = false;         // runs share vertices (their union is taken)
  bool past_end = false;        // a run ends past `vertex_count` (clipped)
  bool any() const {
    return odd_token || start_below_1 || length_below_1 || unsorted || overlap || past_end;
  }
};

// Decodes exactly as the official SceneFun3D `rle_decode` (numpy): values split on whitespace,
// pairs (start, length) as int64 with a trailing odd value dropped, `s = start - 1`, `e = s +
// length` (int64, wrapping like numpy), then `mask[s:e] = 1` with Python slice rules over
// `vertex_count` (a negative bound counts from the end, then bounds clip to [0, n]; e <= s is
// empty). So runs may come in any order, overlap (union), end past the scan (clipped); `0 k`
// gives s = -1, i.e. mask[n-1:k-1], which is the last vertex iff k > n and empty otherwise.
// Throws kBadInput naming `source` only for a value that is not an integer in int64 (numpy
// raises too). Returns sorted, distinct vertex indices; `notes` (optional) says what was lenient.
std::vector<uint32_t> DecodeRleIndicesNumpy(std::string_view text, size_t vertex_count,
                                            const std::string& source,
                                            RleLeniencies* notes = nullptr);

}  // namespace fungraph::io
