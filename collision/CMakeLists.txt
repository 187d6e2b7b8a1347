# collision: obstacles (arm links, fixtures) as FCL geometry, and cable contacts for the solver.
# FCL (with libccd) stays behind this target.
find_package(fcl REQUIRED)
cablepath_module(collision world.cpp cable_contacts.cpp segment_box.cpp)
target_link_libraries(cablepath_collision PUBLIC cablepath::cable cablepath::robot PRIVATE fcl)
