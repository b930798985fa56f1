#pragma once
// The self-contained page: the style sheet, the JSON meta block, one base64 block per point
// block, and the viewer bundle, all inline (docs/cli/view.md). Opens from file:// with no server.
#include <string>

#include "fungraph/view/view_model.h"

namespace fungraph::view {

std::string RenderViewHtml(const ViewDocument& doc);

// JSON text safe inside a <script> element: "</" becomes "<\/" (same JSON value).
std::string ScriptSafeJson(const nlohmann::json& j);

}  // namespace fungraph::view
