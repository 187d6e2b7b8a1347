# optimize: scenario files, the D0 -> D1 -> D2 -> D3 -> d* pipeline (paper, Sec. 2), parallel over
# candidates with OpenMP (the only module that uses it; ForEachParallel serves the view's too),
# checkpoints, checked file output, the supervisor that survives a crashing candidate, and result
# files.
find_package(OpenMP REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
cablepath_module(optimize scenario.cpp pipeline.cpp study.cpp checkpoint.cpp journal.cpp report.cpp files.cpp supervisor.cpp)
target_link_libraries(cablepath_optimize PUBLIC cablepath::sim cablepath::calibrate PRIVATE yaml-cpp OpenMP::OpenMP_CXX
  nlohmann_json::nlohmann_json)
# The build's identity for checkpoint fingerprints (docs/RELIABILITY.md): the version and the
# source's `git describe` when configured (a source tree without git: the version alone).
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE CABLEPATH_GIT_DESCRIBE
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_rc)
if(NOT git_rc EQUAL 0 OR CABLEPATH_GIT_DESCRIBE STREQUAL "")
  set(CABLEPATH_GIT_DESCRIBE "no-git")
endif()
set_source_files_properties(files.cpp PROPERTIES COMPILE_DEFINITIONS
  "CABLEPATH_BUILD_ID=\"${PROJECT_VERSION}+${CABLEPATH_GIT_DESCRIBE}\"")
