# python: the Python package `cablepath` (pybind11; docs/PYTHON.md). Built when CABLEPATH_PYTHON
# is ON, its default when Debian's pybind11-dev and python3-dev are found (OFF in sanitizer and
# fuzzer builds: an instrumented extension needs the sanitizer runtime preloaded into Python).
#
# Build tree: build/python/cablepath/ (the package with its compiled part), so PYTHONPATH=build/python.
# Install tree: PREFIX/${CABLEPATH_PYTHON_INSTALL_DIR}/cablepath/.

# Debian's interpreter by default: the one python3-dev and python3-numpy are built for (a python3
# earlier on the PATH, e.g. a pyenv shim, has neither). -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.7 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(cablepath_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND AND NOT CABLEPATH_SANITIZE AND NOT CABLEPATH_FUZZ)
  set(cablepath_python_default ON)
endif()
option(CABLEPATH_PYTHON "Build and install the Python module (pybind11)" ${cablepath_python_default})
if(NOT CABLEPATH_PYTHON)
  message(STATUS "cablepath: Python module not built (CABLEPATH_PYTHON=OFF; needs pybind11-dev and python3-dev)")
  return()
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "CABLEPATH_PYTHON=ON needs python3-dev and pybind11-dev (apt-get install python3-dev pybind11-dev)")
endif()

# Debian's layout: PREFIX/lib/python3.X/dist-packages is on the Debian interpreter's path for the
# prefixes /usr/local (and /usr), so `cmake --install build` makes `import cablepath` work there.
set(CABLEPATH_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Folder (relative to the install prefix) the package cablepath is installed into")

set(cablepath_python_package ${CMAKE_CURRENT_BINARY_DIR}/cablepath)
pybind11_add_module(cablepath_python NO_EXTRAS module.cpp cable_binding.cpp study_binding.cpp)
target_link_libraries(cablepath_python PRIVATE cablepath::optimize)
target_compile_definitions(cablepath_python PRIVATE CABLEPATH_VERSION="${PROJECT_VERSION}")
# Installed beside __init__.py, the compiled part of a BUILD_SHARED_LIBS=ON build finds the libraries
# it needs (libcablepath_optimize.so and those it links) through its RUNPATH, from the package
# folder to the libraries' folder ($ORIGIN/../../.. for lib/python3.X/dist-packages/cablepath).
cablepath_install_rpath(cablepath_python_rpath "${CABLEPATH_PYTHON_INSTALL_DIR}/cablepath")
set_target_properties(cablepath_python PROPERTIES OUTPUT_NAME _cablepath
  LIBRARY_OUTPUT_DIRECTORY ${cablepath_python_package} INSTALL_RPATH "${cablepath_python_rpath}")
# The pure-Python part beside it, copied at configure time (a change re-runs the configuration).
configure_file(cablepath/__init__.py ${cablepath_python_package}/__init__.py COPYONLY)

install(TARGETS cablepath_python LIBRARY DESTINATION ${CABLEPATH_PYTHON_INSTALL_DIR}/cablepath)
install(FILES cablepath/__init__.py DESTINATION ${CABLEPATH_PYTHON_INSTALL_DIR}/cablepath)

if(NOT CABLEPATH_BUILD_TESTS)
  return()
endif()

# The C++ side of the comparisons: the same runs printed with %.17g.
add_executable(python_reference tests/reference.cpp)
target_link_libraries(python_reference PRIVATE cablepath::cable)

set(cablepath_python_env
  PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
  PYTHONDONTWRITEBYTECODE=1
  CABLEPATH_CLI=$<TARGET_FILE:cablepath>
  CABLEPATH_REFERENCE=$<TARGET_FILE:python_reference>
  CABLEPATH_SOURCE_DIR=${PROJECT_SOURCE_DIR})
foreach(name cantilever cable scenario simulate optimize docs)
  add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${name}.py)
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${cablepath_python_env}" TIMEOUT 300)
endforeach()
# `import cablepath` from an install tree (cmake --install into a temporary prefix).
add_test(NAME python.install
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_installed.sh ${PROJECT_BINARY_DIR} ${Python3_EXECUTABLE}
          ${CABLEPATH_PYTHON_INSTALL_DIR})
set_tests_properties(python.install PROPERTIES TIMEOUT 300)
