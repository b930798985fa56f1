# One gtest executable per module: tests/<module>/*.cpp -> fungraph_<module>_tests.
# Tests that need the real third-party files in ../shared/data skip with a message when absent.
set(FUNGRAPH_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Folder with data/ and models/")
include(GoogleTest)

add_library(fungraph_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/support/fake_http_server.cpp)
target_include_directories(fungraph_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fungraph_test_support PUBLIC fungraph::core GTest::gtest GTest::gmock)
target_compile_definitions(fungraph_test_support PRIVATE
  FUNGRAPH_SHARED_DIR="${FUNGRAPH_SHARED_DIR}" FUNGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FUNGRAPH_BINARY_DIR="${PROJECT_BINARY_DIR}")

set(test_modules core io llm synth dataset detect graph query eval bench apps)
if(FUNGRAPH_VIEWER)
  list(APPEND test_modules view)
endif()
foreach(module ${test_modules})
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT test_sources)
    continue()
  endif()
  set(target fungraph_${module}_tests)
  add_executable(${target} ${test_sources})
  if(module STREQUAL "apps")
    target_link_libraries(${target} PRIVATE fungraph::bench)
  else()
    target_link_libraries(${target} PRIVATE fungraph::${module})
  endif()
  # Tests above io build their fixtures with the synthetic-scene generator.
  if(NOT module MATCHES "^(core|io|llm|synth)$")
    target_link_libraries(${target} PRIVATE fungraph::synth)
  endif()
  target_link_libraries(${target} PRIVATE fungraph_test_support GTest::gtest_main fungraph_warnings)
  # The graph's point filters are checked against Open3D's own (the reference they reproduce).
  if(module STREQUAL "graph")
    target_link_libraries(${target} PRIVATE Open3D::Open3D)
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module})
endforeach()

# The benchmark regression check on fixed synthetic scenes (docs/cli/bench.md): every metric of
# configs/suites/regression.json must equal tests/golden/regression.json (exit 7 otherwise).
add_test(NAME bench_regression
         COMMAND $<TARGET_FILE:fungraph-bench> check
                 --suite ${PROJECT_SOURCE_DIR}/configs/suites/regression.json
                 --golden ${PROJECT_SOURCE_DIR}/tests/golden/regression.json
                 --out ${PROJECT_BINARY_DIR}/bench-regression --log-level warn)
# COST: start it first; it is the longest test.
set_tests_properties(bench_regression PROPERTIES LABELS bench TIMEOUT 1200 COST 1000)

# The 80-line rule of docs/conventions.md: no function in lib/ is longer, except data tables
# (scene layouts, the query lexicon).
# tests/core/function_lengths_test.cpp tests the checker itself.
set(FUNGRAPH_LONG_TABLES BuildKitchen BuildOffice Concepts)
list(JOIN FUNGRAPH_LONG_TABLES "," long_tables)
find_program(FUNGRAPH_PYTHON3 NAMES python3)
if(FUNGRAPH_PYTHON3)
  add_test(NAME function_lengths
           COMMAND ${FUNGRAPH_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py
                   --max-lines 80 --allow "${long_tables}"
                   ${PROJECT_SOURCE_DIR}/lib)
  set_tests_properties(function_lengths PROPERTIES LABELS lint
                       ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()
