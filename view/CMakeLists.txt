# view: the cable seen. A recorded cable, the robot and the fixtures as glTF 2.0 (.glb, written with
# tinygltf), and self-contained HTML pages with the viewer script (three.js from npm, bundled here
# at build time with esbuild and compiled into the library as a string).
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(CABLEPATH_WEB_SRC ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(CABLEPATH_WEB_BIN ${CMAKE_CURRENT_BINARY_DIR}/web CACHE INTERNAL "npm folder of the viewer (node_modules)")
find_program(CABLEPATH_NPM npm)
if(CABLEPATH_NPM)
  file(MAKE_DIRECTORY ${CABLEPATH_WEB_BIN})
  set(stamp ${CABLEPATH_WEB_BIN}/node_modules/.package-lock.json)
  add_custom_command(OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CABLEPATH_WEB_SRC}/package.json
            ${CABLEPATH_WEB_SRC}/package-lock.json ${CABLEPATH_WEB_BIN}
    COMMAND ${CABLEPATH_NPM} ci --no-audit --no-fund --loglevel=error
    WORKING_DIRECTORY ${CABLEPATH_WEB_BIN}
    DEPENDS ${CABLEPATH_WEB_SRC}/package.json ${CABLEPATH_WEB_SRC}/package-lock.json
    COMMENT "view: npm ci in ${CABLEPATH_WEB_BIN} (three, esbuild, playwright-core, gltf-validator; versions pinned)"
    VERBATIM)
  set(CABLEPATH_VIEWER_BUNDLE ${CABLEPATH_WEB_BIN}/viewer.bundle.js)
  add_custom_command(OUTPUT ${CABLEPATH_VIEWER_BUNDLE}
    COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${CABLEPATH_WEB_BIN}/node_modules
            ${CABLEPATH_WEB_BIN}/node_modules/.bin/esbuild ${CABLEPATH_WEB_SRC}/viewer.js --bundle --minify
            --format=iife --target=es2020 --legal-comments=none --log-level=warning
            --outfile=${CABLEPATH_VIEWER_BUNDLE}
    DEPENDS ${CABLEPATH_WEB_SRC}/viewer.js ${stamp}
    COMMENT "view: bundling the viewer script (three.js) with esbuild"
    VERBATIM)
  set(have_viewer ON)
else()
  message(WARNING "cablepath view: npm not found, so the viewer page is not built: `cablepath view --html` and "
                  "the report.html of `cablepath optimize` will say so and be skipped (the .glb files are written). "
                  "Install npm (scripts/setup does) and re-run cmake.")
  set(CABLEPATH_VIEWER_BUNDLE "")
  set(have_viewer OFF)
endif()
set(CABLEPATH_HAVE_VIEWER ${have_viewer} CACHE INTERNAL "the viewer page is built")

add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cpp
  COMMAND ${CMAKE_COMMAND} -DBUNDLE=${CABLEPATH_VIEWER_BUNDLE} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_bundle.cmake
  DEPENDS ${CABLEPATH_VIEWER_BUNDLE} ${CMAKE_CURRENT_SOURCE_DIR}/embed_bundle.cmake
  COMMENT "view: embedding the viewer script"
  VERBATIM)

cablepath_module(view recording.cpp gltf.cpp choice.cpp page.cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cpp)
target_link_libraries(cablepath_view PUBLIC cablepath::optimize PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
