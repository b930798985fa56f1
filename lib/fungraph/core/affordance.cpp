#include "fungraph/core/affordance.h"

#include <stdexcept>

#include "fungraph/core/error.h"

namespace fungraph {
namespace {

struct Entry {
  Affordance affordance;
  std::string_view name;
};

constexpr std::array<Entry, 10> kEntries{{
    {Affordance::kRotate, "rotate"},
    {Affordance::kKeyPress, "key_press"},
    {Affordance::kTipPush, "tip_push"},
    {Affordance::kHookPull, "hook_pull"},
    {Affordance::kPinchPull, "pinch_pull"},
    {Affordance::kHookTurn, "hook_turn"},
    {Affordance::kFootPush, "foot_push"},
    {Affordance::kPlugIn, "plug_in"},
    {Affordance::kUnplug, "unplug"},
    {Affordance::kExclude, "exclude"},
}};

}  // namespace

const std::array<Affordance, kNumAffordanceClasses>& AllAffordanceClasses() {
  // From the enum's class ids, so that kEntries stays the only hand-written list.
  static const std::array<Affordance, kNumAffordanceClasses> classes = [] {
    std::array<Affordance, kNumAffordanceClasses> out{};
    for (int id = 1; id <= kNumAffordanceClasses; ++id) out[id - 1] = static_cast<Affordance>(id);
    return out;
  }();
  return classes;
}

std::string_view AffordanceName(Affordance a) {
  for (const auto& entry : kEntries)
    if (entry.affordance == a) return entry.name;
  throw std::logic_error("AffordanceName: invalid enum value");
}

int AffordanceClassId(Affordance a) {
  if (a == Affordance::kExclude) throw std::logic_error("exclude has no class id");
  return static_cast<int>(a);
}

std::optional<Affordance> AffordanceFromClassId(int class_id) {
  if (class_id < 1 || class_id > kNumAffordanceClasses) return std::nullopt;
  return static_cast<Affordance>(class_id);
}

std::optional<Affordance> FindAffordance(std::string_view name) {
  for (const auto& entry : kEntries)
    if (entry.name == name) return entry.affordance;
  return std::nullopt;
}

std::string ValidAffordanceNames() {
  std::string names;
  for (Affordance a : AllAffordanceClasses()) {
    if (!names.empty()) names += ", ";
    names += AffordanceName(a);
  }
  return names;
}

Affordance ParseAffordance(std::string_view name, const std::string& file) {
  if (auto a = FindAffordance(name)) return *a;
  throw Error(ErrorKind::kBadInput, file, "unknown affordance label", std::string(name),
              "expected one of: " + ValidAffordanceNames() +
                  " (or exclude, which marks a region removed from evaluation)");
}

}  // namespace fungraph
