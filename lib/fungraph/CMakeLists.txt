# Lower rooms never include higher ones. Each room links exactly the rooms it includes:
#   core <- io <- synth, dataset <- detect <- graph;  io <- llm <- graph, query;  query <- eval;
#   bench, view on top.
# llm: the chat-completions client of grounding, naming and relations (libcurl, https).
# Scoring (query, eval) needs no detector, builder or Open3D, so a change there rebuilds only them.
# No room links Open3D: graph's point filters are its own, tested and benchmarked against
# Open3D's (tests/graph, benchmarks/bench_point_ops.cpp), which also keeps its OpenMP threads out.
fungraph_module(core DEPS Eigen3::Eigen TBB::tbb opencv_core nlohmann_json::nlohmann_json Threads::Threads)
# libdeflate: io/png.cpp inflates whole PNG streams in one call (faster than zlib's inflate).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate)  # GLOBAL: fuzz/ links it too
fungraph_module(io DEPS fungraph::core opencv_imgcodecs opencv_imgproc PRIVATE_DEPS JPEG::JPEG PkgConfig::LIBDEFLATE)
fungraph_module(synth DEPS fungraph::io)
fungraph_module(dataset DEPS fungraph::io)
fungraph_module(detect DEPS fungraph::dataset opencv_dnn)
fungraph_module(llm DEPS fungraph::io PRIVATE_DEPS CURL::libcurl OpenSSL::Crypto)
fungraph_module(graph DEPS fungraph::detect fungraph::llm)
fungraph_module(query DEPS fungraph::llm)
fungraph_module(eval DEPS fungraph::query)
fungraph_module(bench DEPS fungraph::eval fungraph::graph fungraph::synth)
# The renderer's per-pixel loops only vectorise when sqrt need not set errno and FP ops may be
# evaluated unconditionally; neither flag changes any result (no fast-math reassociation).
target_compile_options(fungraph_synth PRIVATE -fno-math-errno -fno-trapping-math)
# view: fungraph-view's self-contained HTML pages, above eval (it shows evaluation outcomes). Its
# three.js bundle is built with npm + esbuild and compiled in (viewer/bundle.cmake).
option(FUNGRAPH_VIEWER "Build fungraph-view (needs node and npm to bundle viewer/)" ON)
if(FUNGRAPH_VIEWER)
  include(${PROJECT_SOURCE_DIR}/viewer/bundle.cmake)
  fungraph_module(view DEPS fungraph::eval)
  target_sources(fungraph_view PRIVATE ${FUNGRAPH_VIEWER_ASSETS_CPP})
endif()
