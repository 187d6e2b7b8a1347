# libFuzzer targets (docs/RELIABILITY.md, "Fuzzing"): the scenario loader, the URDF + mesh loader,
# the motion CSV reader and the checkpoint reader. Built with -DCABLEPATH_FUZZ=ON and clang;
# scripts/fuzz runs each for a minute from the seed corpora in tests/fuzz/<target>/.
function(cablepath_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CABLEPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
cablepath_fuzzer(fuzz_scenario fuzz_scenario.cpp cablepath::optimize)
cablepath_fuzzer(fuzz_robot fuzz_robot.cpp cablepath::robot)
cablepath_fuzzer(fuzz_motion_csv fuzz_motion_csv.cpp cablepath::robot)
cablepath_fuzzer(fuzz_checkpoint fuzz_checkpoint.cpp cablepath::optimize)
