#pragma once
// SceneFun3D affordance labels with their official class ids (1..9, FORMATS.md §2) and `exclude`,
// which marks a region removed from evaluation and is never a class.

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace fungraph {

enum class Affordance : int {
  kRotate = 1,
  kKeyPress = 2,
  kTipPush = 3,
  kHookPull = 4,
  kPinchPull = 5,
  kHookTurn = 6,
  kFootPush = 7,
  kPlugIn = 8,
  kUnplug = 9,
  kExclude = 0,  // not a class
};

inline constexpr int kNumAffordanceClasses = 9;

// The nine classes in class-id order (excludes kExclude).
const std::array<Affordance, kNumAffordanceClasses>& AllAffordanceClasses();

// Exact SceneFun3D spelling, e.g. "hook_pull".
std::string_view AffordanceName(Affordance a);
// 1..9; throws std::logic_error for kExclude.
int AffordanceClassId(Affordance a);
// Inverse of AffordanceClassId; nullopt outside 1..9.
std::optional<Affordance> AffordanceFromClassId(int class_id);
// nullopt for an unknown spelling.
std::optional<Affordance> FindAffordance(std::string_view name);
// A class or `exclude` (annotation labels); kBadInput naming `file`, the label, valid spellings.
Affordance ParseAffordance(std::string_view name, const std::string& file = {});
// The nine class names, "rotate, key_press, ..., unplug" (never `exclude`, which is no class).
std::string ValidAffordanceNames();

}  // namespace fungraph
