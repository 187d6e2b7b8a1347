# Microbenchmarks (Google Benchmark). Speed lives here, never in timed tests.
find_package(benchmark REQUIRED)
add_executable(solver_bench solver_bench.cpp)
target_link_libraries(solver_bench PRIVATE cablepath::cable benchmark::benchmark_main)
