# Bundles the browser viewer (viewer/src, three.js pinned by viewer/package-lock.json) with
# esbuild at build time and embeds it into a generated C++ source, FUNGRAPH_VIEWER_ASSETS_CPP.
# npm ci runs in the build folder (a copy of package.json + lockfile), so the source tree stays
# clean and every build folder has its own node_modules; it re-runs only when the lockfile changes.
find_program(FUNGRAPH_NODE node)
find_program(FUNGRAPH_NPM npm)
if(NOT FUNGRAPH_NODE OR NOT FUNGRAPH_NPM)
  message(FATAL_ERROR "fungraph-view bundles its three.js viewer with node and npm, which were not "
                      "found: install Debian's nodejs and npm (scripts/setup.sh does), or configure "
                      "with -DFUNGRAPH_VIEWER=OFF to build without fungraph-view")
endif()
set(viewer_src ${PROJECT_SOURCE_DIR}/viewer)
set(viewer_bin ${PROJECT_BINARY_DIR}/viewer)
file(GLOB viewer_js CONFIGURE_DEPENDS ${viewer_src}/src/*.js)
set(npm_stamp ${viewer_bin}/node_modules/.package-lock.json)
add_custom_command(
  OUTPUT ${npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${viewer_bin}
  COMMAND ${CMAKE_COMMAND} -E copy ${viewer_src}/package.json ${viewer_src}/package-lock.json ${viewer_bin}/
  COMMAND ${FUNGRAPH_NPM} ci --no-audit --no-fund --loglevel=error
  WORKING_DIRECTORY ${viewer_bin}
  DEPENDS ${viewer_src}/package.json ${viewer_src}/package-lock.json
  COMMENT "viewer: npm ci (three.js, esbuild; pinned by viewer/package-lock.json)"
  VERBATIM)
set(viewer_bundle ${viewer_bin}/dist/viewer.js)
add_custom_command(
  OUTPUT ${viewer_bundle}
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${viewer_src}/src ${viewer_bin}/src
  COMMAND ${viewer_bin}/node_modules/.bin/esbuild src/main.js --bundle --minify --format=iife
          --target=es2020 --legal-comments=eof --log-level=warning --outfile=dist/viewer.js
  WORKING_DIRECTORY ${viewer_bin}
  DEPENDS ${npm_stamp} ${viewer_js}
  COMMENT "viewer: esbuild bundle"
  VERBATIM)
set(FUNGRAPH_VIEWER_ASSETS_CPP ${PROJECT_BINARY_DIR}/generated/fungraph/view/viewer_assets.cpp)
add_custom_command(
  OUTPUT ${FUNGRAPH_VIEWER_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DJS=${viewer_bundle} -DCSS=${viewer_src}/src/style.css
          -DOUT=${FUNGRAPH_VIEWER_ASSETS_CPP} -P ${viewer_src}/embed.cmake
  DEPENDS ${viewer_bundle} ${viewer_src}/src/style.css ${viewer_src}/embed.cmake
  COMMENT "viewer: embedding the bundle into viewer_assets.cpp"
  VERBATIM)
