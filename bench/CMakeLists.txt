# Google Benchmark programs. Timing lives here, never in unit tests.
find_package(benchmark REQUIRED)

add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE swarm::core benchmark::benchmark_main swarm::warnings)

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE swarm::sim benchmark::benchmark_main swarm::warnings)

# Simulated CAN bus: write-to-read latency across processes and lossless
# throughput for 2 and 8 nodes, against a pipe wake-up baseline (plain
# program: it forks the nodes, which Google Benchmark's loop does not suit).
add_executable(sim_can_bench sim_can_bench.cpp)
target_link_libraries(sim_can_bench PRIVATE swarm::drivers swarm::warnings)
