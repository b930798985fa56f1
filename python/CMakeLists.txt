# The Python package `fungraph` (docs/python.md): a pybind11 extension `fungraph._core` over the
# library plus the pure-Python package around it. Built into <build>/python/fungraph/, so
# `PYTHONPATH=<build>/python python3 -c 'import fungraph'` works from the build tree; installed
# with `cmake --install` into FUNGRAPH_PYTHON_INSTALL_DIR.

# Debian's interpreter: it has numpy, pytest and matplotlib (a pyenv python3 on PATH may not).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the fungraph module")
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(FATAL_ERROR "FUNGRAPH_PYTHON is ON but no Python 3 interpreter with its headers was "
                      "found (Debian: apt-get install python3-dev); or configure with "
                      "-DFUNGRAPH_PYTHON=OFF")
endif()
# pybind11 uses the Python3 found above (its FindPython mode).
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "FUNGRAPH_PYTHON is ON but pybind11 was not found (Debian: apt-get install "
                      "pybind11-dev; scripts/setup.sh installs it); or configure with "
                      "-DFUNGRAPH_PYTHON=OFF")
endif()
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing
                OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(FATAL_ERROR "FUNGRAPH_PYTHON is ON but ${Python3_EXECUTABLE} cannot import numpy "
                      "(Debian: apt-get install python3-numpy); or configure with "
                      "-DFUNGRAPH_PYTHON=OFF")
endif()

# A shared module can only hold position-independent code: the libraries it links are compiled
# with -fPIC (same results; the executables link the same objects). -fPIC alone lets any exported
# function be interposed at load time, so GCC would not inline a function into its own file's
# callers (PointGrid::Find into the grid queries: 10-20 % of a build); nothing here is interposed.
foreach(module core io dataset detect graph query eval)
  set_target_properties(fungraph_${module} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(fungraph_${module} PRIVATE -fno-semantic-interposition)
endforeach()

set(package_dir ${PROJECT_BINARY_DIR}/python/fungraph)
# NO_EXTRAS: no link-time optimisation (build time on 2 cores); visibility stays hidden.
pybind11_add_module(fungraph_python MODULE NO_EXTRAS
                    ${CMAKE_CURRENT_SOURCE_DIR}/src/module.cpp
                    ${CMAKE_CURRENT_SOURCE_DIR}/src/bind_jobs.cpp)
target_include_directories(fungraph_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fungraph_python PRIVATE fungraph::eval fungraph::graph fungraph_warnings)
set_target_properties(fungraph_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY
                                                 ${package_dir})

# The pure-Python part of the package, copied beside the extension (re-copied when edited).
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fungraph/*.py)
foreach(src ${package_sources})
  get_filename_component(name ${src} NAME)
  configure_file(${src} ${package_dir}/${name} COPYONLY)
endforeach()

set(FUNGRAPH_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE PATH "Where `cmake --install` puts the fungraph package (relative: under the prefix)")
install(TARGETS fungraph_python LIBRARY DESTINATION ${FUNGRAPH_PYTHON_INSTALL_DIR}/fungraph)
install(FILES ${package_sources} DESTINATION ${FUNGRAPH_PYTHON_INSTALL_DIR}/fungraph)

if(FUNGRAPH_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE pytest_missing
                  OUTPUT_QUIET ERROR_QUIET)
  if(pytest_missing)
    message(FATAL_ERROR "the Python tests need pytest for ${Python3_EXECUTABLE} (Debian: apt-get "
                        "install python3-pytest); or configure with -DFUNGRAPH_PYTHON=OFF")
  endif()
  # The suite runs the executables (fungraph-synth makes its scenes, fungraph-eval gives the
  # numbers the bindings must reproduce) and skips the tests on ../shared/data when it is absent.
  add_test(NAME python_bindings
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_bindings PROPERTIES LABELS python TIMEOUT 600 ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FUNGRAPH_BIN_DIR=${PROJECT_BINARY_DIR}/bin;FUNGRAPH_SOURCE_DIR=${PROJECT_SOURCE_DIR};FUNGRAPH_SHARED_DIR=${FUNGRAPH_SHARED_DIR}")
endif()
