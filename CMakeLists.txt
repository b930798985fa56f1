cmake_minimum_required(VERSION 3.22)
project(fungraph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache shares objects between build folders and rebuilds; optional.
find_program(FUNGRAPH_CCACHE ccache)
if(FUNGRAPH_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${FUNGRAPH_CCACHE})
endif()

option(FUNGRAPH_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(FUNGRAPH_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(FUNGRAPH_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FUNGRAPH_FUZZ "Build the libFuzzer targets of fuzz/ (clang; ASan + UBSan; scripts/fuzz.sh)" OFF)
option(FUNGRAPH_PYTHON "Build the Python module `fungraph` (pybind11; docs/python.md)" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Open3D REQUIRED)
find_package(Threads REQUIRED)
# The model path's https transport (lib/fungraph/llm) and its cache keys (SHA-256).
find_package(CURL REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

# Warnings apply to our targets only, never to the third-party headers.
add_library(fungraph_warnings INTERFACE)
target_compile_options(fungraph_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                                   -Wno-deprecated-enum-enum-conversion)
if(FUNGRAPH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# fungraph_module(<name> DEPS <public targets...> PRIVATE_DEPS <private targets...>) builds
# lib/fungraph/<name>/*.cpp into fungraph_<name>. Globbing keeps each module's file list in one
# place: its folder. A module with no sources yet is a header-only interface target.
function(fungraph_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/fungraph/${name}/*.cpp)
  if(sources)
    add_library(fungraph_${name} STATIC ${sources})
    target_include_directories(fungraph_${name} PUBLIC ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(fungraph_${name} PUBLIC ${ARG_DEPS} PRIVATE fungraph_warnings ${ARG_PRIVATE_DEPS})
  else()
    add_library(fungraph_${name} INTERFACE)
    target_include_directories(fungraph_${name} INTERFACE ${PROJECT_SOURCE_DIR}/lib)
    target_link_libraries(fungraph_${name} INTERFACE ${ARG_DEPS})
  endif()
  add_library(fungraph::${name} ALIAS fungraph_${name})
endfunction()

add_subdirectory(lib/fungraph)
add_subdirectory(apps)
if(FUNGRAPH_FUZZ)
  add_subdirectory(fuzz)
endif()

if(FUNGRAPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(FUNGRAPH_PYTHON)
  add_subdirectory(python)
endif()
if(FUNGRAPH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
