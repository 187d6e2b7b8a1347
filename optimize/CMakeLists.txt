# optimize: scenario files, the D0 -> D1 -> D2 -> D3 -> d* pipeline (paper, Sec. 2), parallel over
# candidates with OpenMP (the only module that uses it), checkpoints and result files.
find_package(OpenMP REQUIRED)
find_package(yaml-cpp REQUIRED)
cablepath_module(optimize scenario.cpp pipeline.cpp checkpoint.cpp report.cpp)
target_link_libraries(cablepath_optimize PUBLIC cablepath::sim cablepath::calibrate PRIVATE yaml-cpp OpenMP::OpenMP_CXX)
