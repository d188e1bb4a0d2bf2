# Benchmarks (Google Benchmark): run by hand, never as timed tests. See bench/README.md.
find_package(benchmark REQUIRED)
add_executable(mocart_bench bench_estimator.cpp)
target_link_libraries(mocart_bench PRIVATE mocart_estimator_node benchmark::benchmark mocart_warnings)
