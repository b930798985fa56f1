#pragma once
// Options declared once. Each stage's options struct lists its fields in one OptionTable (name,
// member, unit, help, check). That single list loads JSON (unknown keys are errors naming the
// allowed keys), applies command-line overrides (`--set group.key=value`), validates (every
// violation reported at once) and writes the config actually used.
//
//   struct ProjectionOptions {
//     double depth_tolerance_m = 0.10;
//     static const OptionTable<ProjectionOptions>& Table();
//   };
//   const OptionTable<ProjectionOptions>& ProjectionOptions::Table() {
//     static const OptionTable<ProjectionOptions> t("projection", {
//         Opt("depth_tolerance_m", &ProjectionOptions::depth_tolerance_m, "m",
//             "max |scan depth - image depth| for a visible point", AtLeast(0.0))});
//     return t;
//   }

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "fungraph/core/error.h"

namespace fungraph {

// A check receives the field's value as JSON and returns an empty string when it is valid, or
// what is expected ("must be >= 0").
using OptionCheck = std::function<std::string(const nlohmann::json&)>;

OptionCheck AtLeast(double lo);
OptionCheck GreaterThan(double lo);
OptionCheck InRange(double lo, double hi);  // inclusive
OptionCheck OneOf(std::vector<std::string> allowed);
OptionCheck AllOf(std::vector<OptionCheck> checks);

template <class Owner>
struct OptionField {
  using Member = std::variant<double Owner::*, int Owner::*, int64_t Owner::*, uint64_t Owner::*,
                              bool Owner::*, std::string Owner::*, std::vector<std::string> Owner::*,
                              std::vector<double> Owner::*>;
  std::string name;
  Member member;
  std::string unit;  // "m", "px^2", "" for ratios and counts
  std::string help;
  OptionCheck check;  // may be empty
};

template <class Owner, class M>
OptionField<Owner> Opt(std::string name, M Owner::*member, std::string unit, std::string help,
                       OptionCheck check = {}) {
  return OptionField<Owner>{std::move(name), typename OptionField<Owner>::Member(member),
                            std::move(unit), std::move(help), std::move(check)};
}

namespace detail {
// Parses a command-line string into JSON of the type `like` has. Returns nullopt if it cannot.
std::optional<nlohmann::json> ParseOverrideValue(const std::string& text,
                                                 const nlohmann::json& like);
std::string JoinNames(const std::vector<std::string>& names);
[[noreturn]] void ThrowViolations(const std::string& source, const std::string& group,
                                  const std::vector<std::string>& violations);
}  // namespace detail

template <class Owner>
class OptionTable {
 public:
  OptionTable(std::string group, std::vector<OptionField<Owner>> fields)
      : group_(std::move(group)), fields_(std::move(fields)) {}

  const std::string& group() const { return group_; }
  const std::vector<OptionField<Owner>>& fields() const { return fields_; }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const auto& f : fields_) names.push_back(f.name);
    return names;
  }

  nlohmann::json ToJson(const Owner& o) const {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& f : fields_) j[f.name] = Get(o, f);
    return j;
  }

  // Every violated check, as "group.key: must be ... (got v)".
  std::vector<std::string> Violations(const Owner& o) const {
    std::vector<std::string> out;
    for (const auto& f : fields_) {
      if (!f.check) continue;
      const nlohmann::json v = Get(o, f);
      const std::string problem = f.check(v);
      if (!problem.empty()) out.push_back(group_ + "." + f.name + ": " + problem + " (got " + v.dump() + ")");
    }
    return out;
  }

  void Validate(const Owner& o, const std::string& source) const {
    const auto violations = Violations(o);
    if (!violations.empty()) detail::ThrowViolations(source, group_, violations);
  }

  // Loads the keys present in `j` (an object) over the current values of `o`, then validates.
  // Unknown keys and wrongly typed values are reported together with check violations.
  void FromJson(const nlohmann::json& j, Owner& o, const std::string& source) const {
    std::vector<std::string> problems;
    if (!j.is_object()) {
      problems.push_back(group_ + ": expected a JSON object, got " + j.dump());
      detail::ThrowViolations(source, group_, problems);
    }
    for (const auto& [key, value] : j.items()) {
      const auto* f = Find(key);
      if (!f) {
        problems.push_back(group_ + "." + key + ": unknown key; allowed: " +
                           detail::JoinNames(Names()));
        continue;
      }
      if (!TrySet(o, *f, value))
        problems.push_back(group_ + "." + key + ": wrong type, expected " +
                           TypeName(*f) + " (got " + value.dump() + ")");
    }
    for (auto& v : Violations(o)) problems.push_back(std::move(v));
    if (!problems.empty()) detail::ThrowViolations(source, group_, problems);
  }

  // Applies one `key=value` override given as text; throws a kUsage Error for unknown keys.
  void SetFromString(Owner& o, const std::string& key, const std::string& text) const {
    const auto* f = Find(key);
    if (!f)
      throw Error(ErrorKind::kUsage, {}, "unknown option '" + group_ + "." + key + "'", text,
                  "allowed: " + detail::JoinNames(Names()));
    const auto value = detail::ParseOverrideValue(text, Get(o, *f));
    if (!value || !TrySet(o, *f, *value))
      throw Error(ErrorKind::kUsage, {}, "cannot parse option '" + group_ + "." + key + "' as " +
                                             TypeName(*f), text);
  }

  const OptionField<Owner>* Find(const std::string& key) const {
    for (const auto& f : fields_)
      if (f.name == key) return &f;
    return nullptr;
  }

  // Markdown table of the options with defaults (for docs and --help).
  std::string Describe() const {
    const Owner defaults{};
    std::string out = "| " + group_ + ".key | default | unit | meaning |\n|---|---|---|---|\n";
    for (const auto& f : fields_)
      out += "| " + f.name + " | " + Get(defaults, f).dump() + " | " + f.unit + " | " + f.help + " |\n";
    return out;
  }

 private:
  static nlohmann::json Get(const Owner& o, const OptionField<Owner>& f) {
    return std::visit([&](auto member) { return nlohmann::json(o.*member); }, f.member);
  }

  static std::string TypeName(const OptionField<Owner>& f) {
    static const char* kNames[] = {"number", "integer", "integer", "unsigned integer", "boolean",
                                   "string", "list of strings", "list of numbers"};
    return kNames[f.member.index()];
  }

  static bool TrySet(Owner& o, const OptionField<Owner>& f, const nlohmann::json& v) {
    return std::visit(
        [&](auto member) {
          using T = std::decay_t<decltype(o.*member)>;
          if constexpr (std::is_same_v<T, bool>) {
            if (!v.is_boolean()) return false;
          } else if constexpr (std::is_integral_v<T>) {
            if (!v.is_number_integer()) return false;
            if (std::is_unsigned_v<T> && v.get<int64_t>() < 0) return false;
          } else if constexpr (std::is_floating_point_v<T>) {
            if (!v.is_number()) return false;
          } else if constexpr (std::is_same_v<T, std::string>) {
            if (!v.is_string()) return false;
          } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
            if (!v.is_array()) return false;
            for (const auto& e : v)
              if (!e.is_string()) return false;
          } else {
            if (!v.is_array()) return false;
            for (const auto& e : v)
              if (!e.is_number()) return false;
          }
          o.*member = v.get<T>();
          return true;
        },
        f.member);
  }

  std::string group_;
  std::vector<OptionField<Owner>> fields_;
};

// A config file holds one JSON object per option group: {"projection": {...}, "graph": {...}}.
// Stages take their group with Get(); --set overrides are applied per group; Used() is the
// config actually used, written next to every output.
class Config {
 public:
  Config() = default;
  static Config FromFile(const std::filesystem::path& path);
  static Config FromJson(nlohmann::json root, std::string source);

  // "group.key=value" strings, as given to --set. Syntax errors throw kUsage at once; keys are
  // checked when the group is loaded.
  void AddOverrides(const std::vector<std::string>& assignments);

  template <class Owner>
  Owner Get(const OptionTable<Owner>& table) {
    Owner o{};
    if (root_.contains(table.group())) table.FromJson(root_.at(table.group()), o, source_);
    for (const auto& [key, text] : overrides_[table.group()]) table.SetFromString(o, key, text);
    table.Validate(o, source_ + " with --set overrides");
    used_[table.group()] = table.ToJson(o);
    consumed_.insert(table.group());
    return o;
  }

  // Throws kUsage for overrides of groups this program never loaded (typos in the group name).
  void CheckOverridesConsumed() const;
  // Top-level groups present in the file but not loaded are allowed (paper.json serves every
  // tool); this lists them for the record.
  std::vector<std::string> UnusedFileGroups() const;
  const nlohmann::json& Used() const { return used_; }
  const std::string& source() const { return source_; }

 private:
  nlohmann::json root_ = nlohmann::json::object();
  std::string source_ = "defaults";
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> overrides_;
  nlohmann::json used_ = nlohmann::json::object();
  std::set<std::string> consumed_;
};

}  // namespace fungraph
