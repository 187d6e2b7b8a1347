# sim: one cable on a moving robot over one motion, with contacts, recording Conditions 1-3.
cablepath_module(sim cable_run.cpp)
target_link_libraries(cablepath_sim PUBLIC cablepath::collision)
