#include "fungraph/view/html.h"

#include "fungraph/view/assets.h"

namespace fungraph::view {
namespace {

std::string EscapeHtmlText(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

std::string ScriptSafeJson(const nlohmann::json& j) {
  const std::string text = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size(); ++i) {
    out += text[i];
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') out += '\\';
  }
  return out;
}

std::string RenderViewHtml(const ViewDocument& doc) {
  const std::string scene = doc.meta.value("scene_id", "");
  std::string html;
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"generator\" content=\"fungraph-view\">\n";
  html += "<title>fungraph-view: " + EscapeHtmlText(scene) + "</title>\n<style>\n";
  html += ViewerStyleCss();
  html += "</style>\n</head>\n<body>\n";
  html += "<div id=\"app\"><div id=\"canvas-holder\"></div><aside id=\"panel\"></aside></div>\n";
  html += "<div id=\"tooltip\"></div>\n";
  html += "<script type=\"application/json\" id=\"fungraph-meta\">" + ScriptSafeJson(doc.meta) +
          "</script>\n";
  for (const auto& [id, block] : doc.blocks) {
    html += "<script type=\"application/octet-stream\" id=\"" + id + "\">" +
            Base64Encode(block.bytes) + "</script>\n";
  }
  html += "<script>\n";
  html += ViewerBundleJs();
  html += "\n</script>\n</body>\n</html>\n";
  return html;
}

}  // namespace fungraph::view
