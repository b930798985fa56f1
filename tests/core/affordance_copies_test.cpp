// Core's affordance list (core/affordance.h) is the only one in C++. Code in other languages that
// cannot call it keeps a copy; these tests fail when a copy drifts from core's list.
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "fungraph/core/affordance.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

std::vector<std::string> CoreClassNames() {
  std::vector<std::string> names;
  for (Affordance a : AllAffordanceClasses()) names.emplace_back(AffordanceName(a));
  return names;
}

// The text of `file` between `begin` and the first `end` after it (fails the test when absent).
std::string Block(const std::string& file, const std::string& begin, const std::string& end) {
  const std::string text = testing::ReadText(testing::SourceDir() / file);
  const size_t start = text.find(begin);
  if (start == std::string::npos) {
    ADD_FAILURE() << file << " has no '" << begin << "'";
    return {};
  }
  const size_t stop = text.find(end, start + begin.size());
  if (stop == std::string::npos) {
    ADD_FAILURE() << file << ": no '" << end << "' after '" << begin << "'";
    return {};
  }
  return text.substr(start + begin.size(), stop - start - begin.size());
}

// Every first capture group of `pattern` in `text`, in order.
std::vector<std::string> Captures(const std::string& text, const std::string& pattern) {
  std::vector<std::string> out;
  const std::regex re(pattern);
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    out.push_back((*it)[1].str());
  return out;
}

TEST(AffordanceCopies, ViewerColoursCoverCoreClassesInOrder) {
  const std::string block = Block("viewer/src/main.js", "const AFFORDANCE_COLORS = {", "};");
  EXPECT_EQ(Captures(block, R"(([a-z_]+)\s*:)"), CoreClassNames());
}

TEST(AffordanceCopies, PythonEvalReferenceMatchesCoreClasses) {
  const std::string block = Block("benchmarks/eval_reference.py", "CLASS_NAMES = [", "]");
  EXPECT_EQ(Captures(block, R"re("([a-z_]+)")re"), CoreClassNames());
}

}  // namespace
}  // namespace fungraph
