# Tests mirror sources: tests/<module>/<file>_test.cpp for <module>/<file>.cpp.
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
include(GoogleTest)

function(cablepath_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ${CABLEPATH_TEST_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CABLEPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CABLEPATH_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

set(CABLEPATH_TEST_LIBS cablepath::engine cablepath::cable)
cablepath_test(engine_tests engine/solver_test.cpp engine/chain_test.cpp engine/equilibrium_test.cpp
  engine/body_stages_test.cpp engine/joint_core_test.cpp)
cablepath_test(cable_tests cable/cantilever_test.cpp cable/cable_test.cpp cable/elastica_test.cpp)
cablepath_test(calibrate_tests calibrate/sag_test.cpp calibrate/twist_test.cpp calibrate/markers_test.cpp
  calibrate/example_data_test.cpp)
target_link_libraries(calibrate_tests PRIVATE cablepath::calibrate)

# A tiny consumer built against the installed package (find_package(cablepath)).
add_test(NAME install.consumer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/install/consumer "$<$<BOOL:${CABLEPATH_SANITIZE}>:-fsanitize=address,undefined>")
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300)
# docs/EMBEDDING.md's first example, extracted from the document, built against the installed
# package and run (it exits 0 only if the cable stepped and its metrics are finite).
add_test(NAME install.embedding_doc_example
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/run_doc_example.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR}/docs/EMBEDDING.md "$<$<BOOL:${CABLEPATH_SANITIZE}>:-fsanitize=address,undefined>")
set_tests_properties(install.embedding_doc_example PROPERTIES TIMEOUT 300)

# The command line, end to end.
add_test(NAME cli.cantilever_json
  COMMAND bash -c "$<TARGET_FILE:cablepath> cantilever --length-mm 100 --mass-per-m 0.08 --bend-stiffness 0.071 --json | grep -q '\"settled\": true'")
set(EXPECT_ERROR bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_error.sh)
add_test(NAME cli.cantilever_bad_length
  COMMAND ${EXPECT_ERROR} "length [m] = -0.005" $<TARGET_FILE:cablepath> cantilever
          --length-mm -5 --mass-per-m 0.08 --bend-stiffness 0.071)
add_test(NAME cli.cantilever_bad_number
  COMMAND ${EXPECT_ERROR} "--mass-per-m: not a finite number: 'nan'" $<TARGET_FILE:cablepath>
          cantilever --length-mm 100 --mass-per-m nan --bend-stiffness 0.071)

cablepath_test(collision_tests collision/cable_contacts_test.cpp collision/segment_box_test.cpp
  collision/world_test.cpp)
target_link_libraries(collision_tests PRIVATE cablepath::collision Threads::Threads fcl)

cablepath_test(robot_tests robot/robot_model_test.cpp robot/kinematics_test.cpp
  robot/urdf_loader_test.cpp robot/motion_test.cpp robot/hostile_robot_test.cpp)
target_link_libraries(robot_tests PRIVATE cablepath::robot)

cablepath_test(sim_tests sim/cable_run_test.cpp sim/contact_failure_test.cpp)
target_link_libraries(sim_tests PRIVATE cablepath::sim cablepath::optimize)

find_package(nlohmann_json 3 REQUIRED)
cablepath_test(optimize_tests optimize/pipeline_test.cpp optimize/scenario_test.cpp
  optimize/end_to_end_test.cpp optimize/pruning_test.cpp optimize/report_test.cpp optimize/checkpoint_test.cpp
  optimize/files_test.cpp optimize/hostile_scenario_test.cpp optimize/regression_test.cpp
  optimize/program_test.cpp)
target_link_libraries(optimize_tests PRIVATE cablepath::optimize nlohmann_json::nlohmann_json)
cablepath_test(scenario_markers_tests optimize/scenario_markers_test.cpp)
target_link_libraries(scenario_markers_tests PRIVATE cablepath::optimize)

# The command line: result.json byte-identical for 1 and 2 threads; errors name key and value.
# A folder of another study's checkpoints: refused, or set aside with --restart-stale.
add_test(NAME cli.optimize_restart_stale
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/optimize_restart_stale.sh $<TARGET_FILE:cablepath>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.optimize_restart_stale PROPERTIES TIMEOUT 300)
add_test(NAME cli.optimize_threads_identical
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/optimize_threads.sh $<TARGET_FILE:cablepath>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml)
set_tests_properties(cli.optimize_threads_identical PROPERTIES TIMEOUT 300)
# An optimize run killed (SIGKILL) part way and run again: it simulates exactly the PVs its
# checkpoint lacks, and writes what an uninterrupted run writes.
add_test(NAME cli.optimize_killed_and_resumed
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/optimize_resume.sh $<TARGET_FILE:cablepath>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml nod)
set_tests_properties(cli.optimize_killed_and_resumed PROPERTIES TIMEOUT 300)
# Code style: every tracked C++ file as .clang-format formats it (scripts/format fixes it).
find_program(CLANG_FORMAT_BIN NAMES clang-format clang-format-14)
if(CLANG_FORMAT_BIN)
  add_test(NAME style.clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/format --check)
  set_tests_properties(style.clang_format PROPERTIES ENVIRONMENT "CLANG_FORMAT=${CLANG_FORMAT_BIN}")
endif()
add_test(NAME cli.fk_json
  COMMAND bash -c "$<TARGET_FILE:cablepath> fk ${PROJECT_SOURCE_DIR}/data/robots/viper850/viper850.urdf --joints-deg 0,-90,180,0,0,0 --json | grep -q '\"link5\": {\"xyz_m\": \\[0.48, 0, 0.79'")
add_test(NAME cli.fk_wrong_count
  COMMAND ${EXPECT_ERROR} "--joints-deg: 2 values" $<TARGET_FILE:cablepath> fk
          ${PROJECT_SOURCE_DIR}/data/robots/viper850/viper850.urdf --joints-deg 0,1)
# A motion pose outside the joint limits: refused, naming the scenario and key, with no folder made.
add_test(NAME cli.optimize_bad_motion
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/optimize_bad_motion.sh $<TARGET_FILE:cablepath>
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml ${PROJECT_SOURCE_DIR})
add_test(NAME cli.optimize_missing_out
  COMMAND ${EXPECT_ERROR} "usage: cablepath optimize" $<TARGET_FILE:cablepath> optimize
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml)
add_test(NAME cli.view_bad_rate
  COMMAND ${EXPECT_ERROR} "option --rate-hz: must be > 0, got 0" $<TARGET_FILE:cablepath> view
          ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml --motion yaw0 --rate-hz 0 --out /tmp/cablepath-view-rate.glb)
# view's output paths, checked before the cable is simulated (once after, with the .glb written);
# --html needs the viewer page (npm at build time).
if(CABLEPATH_HAVE_VIEWER)
  add_test(NAME cli.view_html_into_no_folder
    COMMAND ${EXPECT_ERROR} "option --html: no folder" $<TARGET_FILE:cablepath> view
            ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml --motion yaw0 --html /nonexistent-folder/a.html)
  add_test(NAME cli.view_out_and_html_one_file
    COMMAND ${EXPECT_ERROR} "options --out and --html: the same file" $<TARGET_FILE:cablepath> view
            ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml --motion yaw0 --out /tmp/cablepath-view-same
            --html /tmp/cablepath-view-same)
endif()
# An output that is a device: refused before the cable is simulated.
add_test(NAME cli.view_out_is_a_device
  COMMAND ${EXPECT_ERROR} "option --out: '/dev/null': it exists and is not a regular file" $<TARGET_FILE:cablepath>
          view ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml --motion yaw0 --out /dev/null)
# --out below a file: the option named, not a raw filesystem error.
add_test(NAME cli.optimize_out_below_a_file
  COMMAND ${EXPECT_ERROR} "option --out: cannot make the folder" $<TARGET_FILE:cablepath> optimize
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --motion nod --out
          ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt/sub)

add_test(NAME cli.simulate_writes_metrics
  COMMAND bash -c "d=$(mktemp -d) && $<TARGET_FILE:cablepath> simulate ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml --out $d && test $(wc -l < $d/metrics.csv) -gt 100 && head -1 $d/metrics.csv | grep -q max_impulse_ns && rm -rf $d")
set_tests_properties(cli.simulate_writes_metrics PROPERTIES TIMEOUT 300)
add_test(NAME cli.simulate_failed_run
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/simulate_failed_run.sh $<TARGET_FILE:cablepath>
          ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml ${PROJECT_SOURCE_DIR})
add_test(NAME cli.simulate_markers_compare
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/markers_roundtrip.sh $<TARGET_FILE:cablepath>
          ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml)
set_tests_properties(cli.simulate_markers_compare PROPERTIES TIMEOUT 300)

# Calibration (docs/CALIBRATION.md): the example tables, and errors naming file, line and value.
add_test(NAME cli.calibrate_example_json
  COMMAND bash -c "$<TARGET_FILE:cablepath> calibrate --sag-csv ${PROJECT_SOURCE_DIR}/data/calibration/sag-example.csv --mass-per-m 0.08 --twist-csv ${PROJECT_SOURCE_DIR}/data/calibration/twist-example.csv --length-mm 300 --json | grep -q '\"joints\": 60'")
add_test(NAME cli.calibrate_bad_row
  COMMAND ${EXPECT_ERROR} "sag-drop-too-long.csv' line 4, column drop_mm: 130 is larger than the length 120"
          $<TARGET_FILE:cablepath> calibrate --sag-csv ${CMAKE_CURRENT_SOURCE_DIR}/data/sag-drop-too-long.csv
          --mass-per-m 0.08)
add_test(NAME cli.calibrate_twist_needs_length
  COMMAND ${EXPECT_ERROR} "--twist-csv and --length-mm go together" $<TARGET_FILE:cablepath> calibrate
          --sag-csv ${PROJECT_SOURCE_DIR}/data/calibration/sag-example.csv --mass-per-m 0.08
          --twist-csv ${PROJECT_SOURCE_DIR}/data/calibration/twist-example.csv)

# A cell around the real-mesh KR5 (dart-doc): deterministic across threads, and it finds a d*.
add_test(NAME cli.optimize_kr5_mesh_cell
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/optimize_threads.sh $<TARGET_FILE:cablepath>
          ${PROJECT_SOURCE_DIR}/data/scenarios/kr5-transit.yaml "\"best\": {\"total_sub_segments\"")
set_tests_properties(cli.optimize_kr5_mesh_cell PROPERTIES TIMEOUT 300)

# The cable seen: glTF export, the viewer page and the report (tests/view/).
add_subdirectory(view)

# The fault model (docs/RELIABILITY.md): a crashing, killed or hanging candidate, a full disk, two
# runs on one folder, a stopped supervisor.
foreach(mode crash kill hang hang_group disk_full lock stop)
  add_test(NAME cli.fault_${mode}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/faults.sh ${mode} $<TARGET_FILE:cablepath>
            ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml)
  set_tests_properties(cli.fault_${mode} PROPERTIES TIMEOUT 300)
endforeach()
# Outputs never over inputs; option values that are options; counts beyond their limits.
add_test(NAME cli.motion_out_is_the_scenario
  COMMAND ${EXPECT_ERROR} "is the input" $<TARGET_FILE:cablepath> motion
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --motion nod
          --out ${CMAKE_CURRENT_SOURCE_DIR}/data/../data/mini-scenario.yaml)
add_test(NAME cli.motion_out_is_a_folder
  COMMAND ${EXPECT_ERROR} "is a folder; give the CSV file to write" $<TARGET_FILE:cablepath> motion
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --motion nod --out ${PROJECT_BINARY_DIR})
add_test(NAME cli.optimize_out_is_the_urdf
  COMMAND ${EXPECT_ERROR} "is the input" $<TARGET_FILE:cablepath> optimize
          ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --out ${PROJECT_SOURCE_DIR}/data/robots/viper850/viper850.urdf)
add_test(NAME cli.optimize_out_takes_no_option
  COMMAND ${EXPECT_ERROR} "option --out: expected a value, got the option '--quiet'" $<TARGET_FILE:cablepath>
          optimize ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --out --quiet)
add_test(NAME cli.optimize_pv_timeout_limit
  COMMAND ${EXPECT_ERROR} "option --pv-timeout: expected 0 to 1000000 s, got -1"
          $<TARGET_FILE:cablepath> optimize ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --pv-timeout -1
          --out ${PROJECT_BINARY_DIR}/never-written)
add_test(NAME cli.optimize_pv_timeout_needs_the_supervisor
  COMMAND ${EXPECT_ERROR} "option --pv-timeout: the supervisor watches for hangs, and --no-supervisor runs none"
          $<TARGET_FILE:cablepath> optimize ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --pv-timeout 5
          --no-supervisor --out ${PROJECT_BINARY_DIR}/never-written)
add_test(NAME cli.optimize_threads_limit
  COMMAND ${EXPECT_ERROR} "option --threads: expected a whole number from 0 to 256, got 100000"
          $<TARGET_FILE:cablepath> optimize ${CMAKE_CURRENT_SOURCE_DIR}/data/mini-scenario.yaml --threads 100000
          --out ${PROJECT_BINARY_DIR}/never-written)
