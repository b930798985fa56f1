#include "fungraph/llm/reply_json.h"

#include "fungraph/core/json_parse.h"

namespace fungraph::llm {

nlohmann::json FirstJsonObject(const std::string& text) {
  for (size_t start = text.find('{'); start != std::string::npos;
       start = text.find('{', start + 1)) {
    int depth = 0;
    bool in_string = false, escape = false;
    for (size_t i = start; i < text.size(); ++i) {
      const char c = text[i];
      if (in_string) {
        if (escape)
          escape = false;
        else if (c == '\\')
          escape = true;
        else if (c == '"')
          in_string = false;
        continue;
      }
      if (c == '"')
        in_string = true;
      else if (c == '{')
        ++depth;
      else if (c == '}' && --depth == 0) {
        const auto j = TryParseJson(text.substr(start, i - start + 1));
        if (j && j->is_object()) return *j;
        break;
      }
    }
  }
  return nullptr;
}

}  // namespace fungraph::llm
