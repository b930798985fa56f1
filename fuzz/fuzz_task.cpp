// libFuzzer target: the task parser of the rule grounder (free text).
#include "fuzz_common.h"
#include <string>

#include "fungraph/query/task_parser.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(fungraph::fuzz::AsText(data, size));
  return fungraph::fuzz::Expect([&] { fungraph::query::ParseTask(text); });
}
