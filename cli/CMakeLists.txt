# cli: the `cablepath` command. The only place that parses command lines (CLI11) and prints.
find_package(CLI11 REQUIRED)
add_executable(cablepath main.cpp cmd_cantilever.cpp cmd_robot.cpp cmd_simulate.cpp cmd_optimize.cpp cmd_view.cpp)
target_link_libraries(cablepath PRIVATE cablepath::optimize cablepath::view CLI11::CLI11)
target_compile_definitions(cablepath PRIVATE CABLEPATH_VERSION="${PROJECT_VERSION}")
install(TARGETS cablepath)
