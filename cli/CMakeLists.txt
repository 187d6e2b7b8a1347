# cli: the `cablepath` command. The only place that parses command lines (CLI11) and prints.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(cablepath main.cpp cmd_cantilever.cpp cmd_calibrate.cpp cmd_markers.cpp cmd_robot.cpp cmd_simulate.cpp cmd_optimize.cpp cmd_view.cpp)
target_link_libraries(cablepath PRIVATE cablepath::optimize cablepath::view cablepath::calibrate CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(cablepath PRIVATE CABLEPATH_VERSION="${PROJECT_VERSION}")
install(TARGETS cablepath)
