#include "fungraph/core/up_axis.h"

namespace fungraph {

const std::vector<std::string>& UpAxisNames() {
  static const std::vector<std::string> names = {"x", "y", "z", "-x", "-y", "-z"};
  return names;
}

std::optional<UpAxis> ParseUpAxis(std::string_view name) {
  const bool negative = name.size() == 2 && name[0] == '-';
  if (name.size() != (negative ? 2u : 1u)) return std::nullopt;
  const char c = name.back();
  if (c < 'x' || c > 'z') return std::nullopt;
  return UpAxis{c - 'x', negative ? -1.0 : 1.0};
}

}  // namespace fungraph
