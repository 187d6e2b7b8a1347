cmake_minimum_required(VERSION 3.22)
project(cablepath VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CABLEPATH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CABLEPATH_BUILD_BENCH "Build the Google Benchmark microbenchmarks" ON)
# docs/RELIABILITY.md: the whole suite under AddressSanitizer + UndefinedBehaviorSanitizer, every
# finding fatal (scripts/test-sanitized, run by CI in build-asan).
option(CABLEPATH_SANITIZE "Build with ASan + UBSan, errors fatal" OFF)
# libFuzzer targets (tests/fuzz/, scripts/fuzz); needs clang (CC=clang CXX=clang++).
option(CABLEPATH_FUZZ "Build the libFuzzer targets (clang)" OFF)

# Determinism contract (docs/DETERMINISM.md): no FMA contraction, no fast-math.
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra -Wshadow -Wmissing-declarations)
# Each of the project's functions starts on a 64-byte line, so that a change elsewhere in the link
# does not move the hot loops across fetch boundaries: with 16-byte starts an unrelated change once
# made the default study's one-thread run take 2.6 % more CPU (7.54 s against 7.35;
# docs/PERFORMANCE.md). No effect on any result.
add_compile_options(-falign-functions=64)
# GCC 12 reports a false -Wrestrict inside libstdc++ for some string concatenations (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)
endif()

if(CABLEPATH_SANITIZE OR CABLEPATH_FUZZ)
  set(cablepath_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  if(CABLEPATH_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "CABLEPATH_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
    endif()
    # Every library instrumented for coverage; the fuzz targets link libFuzzer's main.
    list(APPEND cablepath_sanitizers -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${cablepath_sanitizers})
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

include(GNUInstallDirs)
set(CABLEPATH_INSTALL_INCLUDE ${CMAKE_INSTALL_INCLUDEDIR}/cablepath)
# BUILD_SHARED_LIBS=ON builds every module as a shared library: installed, the libraries find each
# other and the command line and the Python module find them, wherever the prefix is moved. Each
# installed binary's RUNPATH is $ORIGIN and the path from its folder to the libraries' folder
# (cablepath_install_rpath); RUNPATH is not inherited, so every library carries its own ($ORIGIN).
# A folder given as an absolute path ties the install to that place: the RUNPATH is then absolute.
function(cablepath_install_rpath out dir)
  if(IS_ABSOLUTE "${dir}" OR IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
    set(${out} "${CMAKE_INSTALL_FULL_LIBDIR}" PARENT_SCOPE)
    return()
  endif()
  file(RELATIVE_PATH rel "/prefix/${dir}" "/prefix/${CMAKE_INSTALL_LIBDIR}")
  string(REGEX REPLACE "/$" "" rel "${rel}")
  if(rel STREQUAL "")
    set(${out} "$ORIGIN" PARENT_SCOPE)
  else()
    set(${out} "$ORIGIN/${rel}" PARENT_SCOPE)
  endif()
endfunction()
cablepath_install_rpath(CMAKE_INSTALL_RPATH "${CMAKE_INSTALL_BINDIR}")
cablepath_install_rpath(cablepath_library_rpath "${CMAKE_INSTALL_LIBDIR}")

# cablepath_module(NAME SOURCES... ) declares cablepath_NAME with alias cablepath::NAME.
function(cablepath_module name)
  add_library(cablepath_${name} ${ARGN})
  add_library(cablepath::${name} ALIAS cablepath_${name})
  set_target_properties(cablepath_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    INSTALL_RPATH "${cablepath_library_rpath}")
  target_include_directories(cablepath_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CABLEPATH_INSTALL_INCLUDE}>)
endfunction()

add_subdirectory(engine)
add_subdirectory(cable)
add_subdirectory(calibrate)
add_subdirectory(robot)
add_subdirectory(collision)
add_subdirectory(sim)
add_subdirectory(optimize)
add_subdirectory(view)
add_subdirectory(cli)
if(BUILD_SHARED_LIBS)
  # The command line's own modules, installed for it (not part of the exported package, which is
  # the solver: cablepath::engine and cablepath::cable).
  install(TARGETS cablepath_calibrate cablepath_robot cablepath_collision cablepath_sim cablepath_optimize
    cablepath_view)
endif()

if(CABLEPATH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CABLEPATH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CABLEPATH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# The Python package (pybind11), when its packages are found: python/CMakeLists.txt, docs/PYTHON.md.
add_subdirectory(python)

# Installable, exported package: find_package(cablepath) gives cablepath::engine, cablepath::cable, ...
include(CMakePackageConfigHelpers)
install(EXPORT cablepathTargets NAMESPACE cablepath:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cablepath)
configure_package_config_file(cmake/cablepathConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cablepathConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cablepath)
# 0.x: a minor version may change the API, so find_package(cablepath 0.2) accepts 0.2.* only.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cablepathConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cablepathConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/cablepathConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cablepath)
