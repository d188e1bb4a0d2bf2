# Benchmarks (Google Benchmark): run by hand, never as timed tests. See bench/README.md.
find_package(benchmark REQUIRED)
add_executable(mocart_bench bench_estimator.cpp)
target_link_libraries(mocart_bench PRIVATE mocart_estimator_node benchmark::benchmark mocart_warnings)

# The recorder benchmark's paced publisher and loss counter (bench/recorder_loss.sh; also used by the recorder's
# integration tests).
add_executable(mocart-bench-publisher bench_publisher.cpp)
target_link_libraries(mocart-bench-publisher PRIVATE mocart_bus CLI11::CLI11 mocart_warnings)

# The offline benchmark's pass-through copy through LogReader/LogWriter (bench/offline.sh).
add_executable(mocart-bench-logcopy bench_logcopy.cpp)
target_link_libraries(mocart-bench-logcopy PRIVATE mocart_bus CLI11::CLI11 mocart_warnings)
# The latency benchmark's floor: republishes ENCODERS' bytes on ENCODERS_RELAY, no decode (bench/latency.sh).
add_executable(mocart-bench-relay bench_relay.cpp)
target_link_libraries(mocart-bench-relay PRIVATE mocart_bus CLI11::CLI11 mocart_warnings)
