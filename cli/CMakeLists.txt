# cli: the `cablepath` command. The only place that parses command lines and prints.
add_executable(cablepath main.cpp cmd_cantilever.cpp cmd_robot.cpp cmd_simulate.cpp cmd_optimize.cpp)
target_link_libraries(cablepath PRIVATE cablepath::optimize)
install(TARGETS cablepath)
