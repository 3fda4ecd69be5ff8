# Warning and sanitizer flags for the project's own targets. Generated code
# (fastddsgen output) does not use swarm_warnings.
add_library(swarm_warnings INTERFACE)
add_library(swarm::warnings ALIAS swarm_warnings)
target_compile_options(swarm_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wnull-dereference
  -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)
if(SWARM_WERROR)
  target_compile_options(swarm_warnings INTERFACE -Werror)
endif()

# No fused multiply-add contraction: the robots (aarch64, armhf) and the
# simulator host (x86-64) then round every floating-point operation alike,
# so a learned population and a run replay identically on all of them.
add_compile_options(-ffp-contract=off)

if(SWARM_SANITIZE)
  # Whole build, so that every object (and the tests' main) agrees on the
  # instrumentation.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# swarm_folder_library(<short> SOURCES ... PUBLIC_LINKS ... PRIVATE_LINKS ...)
# Adds the library of one folder of the layout: target swarm_<short>, alias
# swarm::<short>, sources under FOLDER/src/, public headers under
# FOLDER/include/swarm/FOLDER/.
function(swarm_folder_library short)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINKS;PRIVATE_LINKS" ${ARGN})
  set(name swarm_${short})
  add_library(${name} STATIC ${ARG_SOURCES})
  add_library(swarm::${short} ALIAS ${name})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LINKS} PRIVATE swarm::warnings ${ARG_PRIVATE_LINKS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
