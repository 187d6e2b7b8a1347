# Microbenchmarks (Google Benchmark). Speed lives here, never in timed tests.
find_package(benchmark REQUIRED)
add_executable(solver_bench solver_bench.cpp)
target_link_libraries(solver_bench PRIVATE cablepath::cable benchmark::benchmark_main)
add_executable(contact_bench contact_bench.cpp)
target_link_libraries(contact_bench PRIVATE cablepath::collision benchmark::benchmark_main)
target_compile_definitions(contact_bench PRIVATE CABLEPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(optimize_bench optimize_bench.cpp)
target_link_libraries(optimize_bench PRIVATE cablepath::optimize benchmark::benchmark_main)
target_compile_definitions(optimize_bench PRIVATE CABLEPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The same cable in MuJoCo and Bullet beside cablepath (only where those are installed).
add_subdirectory(peers)
