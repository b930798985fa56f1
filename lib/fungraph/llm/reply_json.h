#pragma once
// The JSON object in a model's reply. Servers without JSON mode, and models that ignore it, wrap
// the object in prose or ```json fences; every step that parses a reply (grounding, naming, the
// relation vote) reads it through this one lenient reader.

#include <nlohmann/json.hpp>
#include <string>

namespace fungraph::llm {

// The first balanced {...} of `text` (strings and escapes respected) that parses as a JSON
// object, or null when there is none.
nlohmann::json FirstJsonObject(const std::string& text);

}  // namespace fungraph::llm
