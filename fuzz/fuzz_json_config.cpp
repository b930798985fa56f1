// libFuzzer target: JSON config files (comments allowed) loaded into an option table with one
// field of every option type, as every tool loads its groups.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_common.h"
#include "fungraph/core/options.h"

namespace {

struct FuzzOptions {
  double ratio = 0.5;
  int count = 3;
  int64_t seed = 7;
  uint64_t limit = 10;
  bool flag = false;
  std::string mode = "a";
  std::vector<std::string> classes{"x"};
  std::vector<double> values{1.0};
  static const fungraph::OptionTable<FuzzOptions>& Table() {
    using fungraph::Opt;
    static const fungraph::OptionTable<FuzzOptions> t(
        "fuzz", {Opt("ratio", &FuzzOptions::ratio, "", "", fungraph::InRange(0.0, 1.0)),
                 Opt("count", &FuzzOptions::count, "", "", fungraph::AtLeast(0.0)),
                 Opt("seed", &FuzzOptions::seed, "", ""),
                 Opt("limit", &FuzzOptions::limit, "", "", fungraph::GreaterThan(0.0)),
                 Opt("flag", &FuzzOptions::flag, "", ""),
                 Opt("mode", &FuzzOptions::mode, "", "", fungraph::OneOf({"a", "b"})),
                 Opt("classes", &FuzzOptions::classes, "", ""),
                 Opt("values", &FuzzOptions::values, "", "")});
    return t;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fungraph::fuzz::WriteInput(data, size, "config.json");
  return fungraph::fuzz::Expect([&] {
    fungraph::Config config = fungraph::Config::FromFile(path);
    config.Get(FuzzOptions::Table());
    config.Used();
  });
}
