# Google Benchmark programs. Timing lives here, never in unit tests.
find_package(benchmark REQUIRED)

add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE swarm::core benchmark::benchmark_main swarm::warnings)

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE swarm::sim benchmark::benchmark_main swarm::warnings)
