#include "fungraph/io/rle.h"

#include <algorithm>
#include <utility>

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

namespace {

// Python's slice bound for a sequence of length n (step 1): negative counts from the end, then
// clipped to [0, n].
int64_t SliceBound(int64_t v, int64_t n) {
  if (v < 0) {
    v += n;
    if (v < 0) v = 0;
  } else if (v > n) {
    v = n;
  }
  return v;
}

int64_t WrapAdd(int64_t a, int64_t b) {  // numpy int64 arithmetic wraps
  return static_cast<int64_t>(static_cast<uint64_t>(a) + static_cast<uint64_t>(b));
}

}  // namespace

std::vector<uint32_t> DecodeRleIndicesNumpy(std::string_view text, size_t vertex_count,
                                            const std::string& source, RleLeniencies* notes) {
  RleLeniencies local;
  RleLeniencies& n = notes ? *notes : local;
  const auto tokens = detail::SplitWhitespace(text);
  const auto parse = [&](std::string_view t) {
    // numpy's int64 conversion of a str: optional sign, decimal digits.
    std::string_view digits = t;
    bool negative = false;
    if (!digits.empty() && (digits.front() == '+' || digits.front() == '-')) {
      negative = digits.front() == '-';
      digits.remove_prefix(1);
    }
    const bool all_digits =
        !digits.empty() &&
        std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
    const auto v = all_digits ? detail::ParseInt(negative ? t : digits) : std::nullopt;
    if (!v)
      ThrowBadInput(source,
                    "RLE value is not an integer in int64 (the official decoder fails on it too)",
                    detail::Shorten(t));
    return *v;
  };
  if (tokens.size() % 2 != 0) n.odd_token = true;
  const int64_t size = static_cast<int64_t>(vertex_count);
  std::vector<std::pair<int64_t, int64_t>> runs;  // [lo, hi) after slice rules, non-empty
  runs.reserve(tokens.size() / 2);
  int64_t previous_lo = INT64_MIN, previous_hi = INT64_MIN;
  bool sorted_so_far = true;
  for (size_t i = 0; i + 1 < tokens.size(); i += 2) {
    const int64_t start = parse(tokens[i]);
    const int64_t length = parse(tokens[i + 1]);
    if (start < 1) n.start_below_1 = true;
    if (length < 1) n.length_below_1 = true;
    const int64_t s = WrapAdd(start, -1);
    const int64_t e = WrapAdd(s, length);
    if (start >= 1 && length >= 1 && (start - 1 >= size || e > size)) n.past_end = true;
    const int64_t lo = SliceBound(s, size), hi = SliceBound(e, size);
    if (lo >= hi) continue;
    if (sorted_so_far && lo < previous_lo) sorted_so_far = false;
    if (lo < previous_hi && lo >= previous_lo) n.overlap = true;
    previous_lo = lo;
    previous_hi = std::max(previous_hi, hi);
    runs.emplace_back(lo, hi);
  }
  if (!sorted_so_far) {
    n.unsorted = true;
    std::sort(runs.begin(), runs.end());
    for (size_t k = 1; k < runs.size(); ++k)
      if (runs[k].first < runs[k - 1].second) n.overlap = true;
  }
  std::vector<uint32_t> indices;
  int64_t covered = 0;  // everything below is emitted
  for (const auto& [lo, hi] : runs) {
    for (int64_t v = std::max(lo, covered); v < hi; ++v)
      indices.push_back(static_cast<uint32_t>(v));
    covered = std::max(covered, hi);
  }
  return indices;
}

}  // namespace fungraph::io
