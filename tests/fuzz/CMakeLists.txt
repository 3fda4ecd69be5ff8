# libFuzzer targets for every parser and decoder (clang only; preset `fuzz`).
# scripts/run-fuzzers.sh runs each for a bounded time from tests/fuzz/corpus/.
function(swarm_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} swarm::warnings)
endfunction()

swarm_add_fuzzer(fuzz_range_frame SOURCES range_frame_fuzz.cpp LINKS swarm::drivers)
swarm_add_fuzzer(fuzz_maze_grid SOURCES maze_grid_fuzz.cpp LINKS swarm::sim)
swarm_add_fuzzer(fuzz_population_codec SOURCES population_codec_fuzz.cpp LINKS swarm::core)
swarm_add_fuzzer(fuzz_scenario SOURCES scenario_fuzz.cpp LINKS swarm::sim)
