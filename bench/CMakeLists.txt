# Google Benchmark programs. Timing lives here, never in unit tests.
find_package(benchmark REQUIRED)

add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE swarm::core benchmark::benchmark_main swarm::warnings)
# The scan world the crossing gate's tests use (tests/core/scan_test_world.hpp).
target_include_directories(core_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE swarm::sim benchmark::benchmark_main swarm::warnings)

# Simulated CAN bus: write-to-read latency across processes and lossless
# throughput for 2 and 8 nodes, against a pipe wake-up baseline (plain
# program: it forks the nodes, which Google Benchmark's loop does not suit).
add_executable(sim_can_bench sim_can_bench.cpp)
target_link_libraries(sim_can_bench PRIVATE swarm::drivers swarm::warnings)

# Control-loop wake-up latency on absolute deadlines (PeriodicWakeup), with
# and without SCHED_FIFO; scripts/bench_loop_timing.sh compares it with
# cyclictest in the same session.
add_executable(loop_timing_bench loop_timing_bench.cpp)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(loop_timing_bench PRIVATE swarm::firmware CLI11::CLI11 nlohmann_json::nlohmann_json
                      Threads::Threads swarm::warnings)

# firmware_app itself against a simulated plant: start-up with a saved
# population of N classifiers, and the control loop's timing from its
# --stats (scripts/bench_loop_timing.sh runs it next to cyclictest).
add_executable(firmware_bench firmware_bench.cpp)
target_link_libraries(firmware_bench PRIVATE swarm::firmware swarm::drivers CLI11::CLI11
                      nlohmann_json::nlohmann_json swarm::warnings)
add_dependencies(firmware_bench firmware_app)
