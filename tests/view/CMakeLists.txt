# view: the .glb read back (tinygltf) and validated (gltf-validator), the viewer page and the
# report in headless Chromium, the command line of `view`.
find_package(TinyGLTF REQUIRED)
cablepath_test(view_tests gltf_test.cpp)
target_link_libraries(view_tests PRIVATE cablepath::view TinyGLTF::TinyGLTF)

set(scenario ${PROJECT_SOURCE_DIR}/data/scenarios/viper850-pick-place.yaml)
set(mini ${PROJECT_SOURCE_DIR}/tests/data/mini-scenario.yaml)
find_program(CABLEPATH_NODE NAMES node nodejs)
if(CABLEPATH_HAVE_VIEWER AND CABLEPATH_NODE)
  # NODE_PATH inside the bash string: a CMake list there would split the command at its ';'.
  set(node_env "NODE_PATH=${CABLEPATH_WEB_BIN}/node_modules")
  # The default scenario's fixed cable as .glb: no error or warning from the glTF validator.
  add_test(NAME view.glb_validates
    COMMAND bash -c "d=$(mktemp -d) && $<TARGET_FILE:cablepath> view ${scenario} --out $d/cell.glb >/dev/null && ${node_env} ${CABLEPATH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_glb.mjs $d/cell.glb; rc=$?; rm -rf $d; exit $rc")
  # The viewer page in headless Chromium (skips, exit 77, when there is none).
  add_test(NAME view.page_in_browser
    COMMAND bash -c "d=$(mktemp -d) && $<TARGET_FILE:cablepath> view ${scenario} --html $d/cell.html >/dev/null && ${node_env} ${CABLEPATH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page_test.mjs $d/cell.html; rc=$?; rm -rf $d; exit $rc")
  # optimize writes a .glb per motion and report.html, which passes the same browser checks.
  add_test(NAME view.report_in_browser
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_test.sh $<TARGET_FILE:cablepath> ${mini} ${CABLEPATH_NODE}
            ${CMAKE_CURRENT_SOURCE_DIR} ${CABLEPATH_WEB_BIN}/node_modules)
  set_tests_properties(view.glb_validates view.page_in_browser view.report_in_browser PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  # Visible, never a silent pass: without npm (or node) at build time these checks cannot run.
  foreach(t view.glb_validates view.page_in_browser view.report_in_browser)
    add_test(NAME ${t} COMMAND bash -c "echo 'SKIPPED: npm or node was missing when cablepath was built (no viewer, no validator); install them (scripts/setup) and re-run cmake'; exit 77")
    set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# The command line of view: errors name the option and value.
set(EXPECT_ERROR bash ${PROJECT_SOURCE_DIR}/tests/cli/expect_error.sh)
add_test(NAME cli.view_bad_segment
  COMMAND ${EXPECT_ERROR} "--pv: no segment 'C9' (segments: C3, C4)" $<TARGET_FILE:cablepath> view ${scenario}
          --motion yaw0 --pv C9:0 --out /tmp/cablepath-view-refused.glb)
add_test(NAME cli.view_bad_index
  COMMAND ${EXPECT_ERROR} "--pv: index '99999999' of segment C3 is not a whole number in 0.." $<TARGET_FILE:cablepath>
          view ${scenario} --motion yaw0 --pv C3:99999999 --out /tmp/cablepath-view-refused.glb)
add_test(NAME cli.view_needs_motion
  COMMAND ${EXPECT_ERROR} "--motion: missing; scenario '${scenario}' has 10 motions (yaw-90, yaw-75," $<TARGET_FILE:cablepath>
          view ${scenario} --pv C3:0 --out /tmp/cablepath-view-refused.glb)
add_test(NAME cli.view_needs_output
  COMMAND ${EXPECT_ERROR} "usage: cablepath view" $<TARGET_FILE:cablepath> view ${scenario})
# Every command answers --help with its own usage; --version names the project's version.
add_test(NAME cli.help_per_command
  COMMAND bash -c "for c in cantilever calibrate compare-markers fk motion simulate optimize view; do $<TARGET_FILE:cablepath> $c --help | grep -q \"usage: cablepath $c\" || { echo \"no usage from $c --help\"; exit 1; }; done")
add_test(NAME cli.version
  COMMAND bash -c "$<TARGET_FILE:cablepath> --version | grep -qx 'cablepath ${PROJECT_VERSION}'")
