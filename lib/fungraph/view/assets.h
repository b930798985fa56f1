#pragma once
// The browser viewer compiled into fungraph: viewer/src bundled with three.js by esbuild at build
// time (viewer/bundle.cmake), so a page needs nothing beside the executable.
#include <string_view>

namespace fungraph::view {

std::string_view ViewerBundleJs();  // minified IIFE that draws the page (viewer/src/main.js)
std::string_view ViewerStyleCss();  // viewer/src/style.css

}  // namespace fungraph::view
