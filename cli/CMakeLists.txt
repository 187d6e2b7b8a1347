# cli: the `cablepath` command. The only place that parses command lines and prints.
add_executable(cablepath main.cpp cmd_cantilever.cpp)
target_link_libraries(cablepath PRIVATE cablepath::cable)
install(TARGETS cablepath)
