cmake_minimum_required(VERSION 3.25)
# Checks the dependency rules of DESIGN.md on the sources themselves:
#   cmake -DSOURCE_DIR=<tree> -P dependency_rules.cmake
# Fails (FATAL_ERROR) naming file, line and include for every violation.
#   firmware_app -> core, drivers, transport (and idl)
#   sim          -> core, drivers            (sim/hil also -> transport, idl)
#   transport    -> idl, core
#   drivers      -> Linux headers only
#   core         -> Eigen and the C++ standard library only
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "dependency_rules.cmake: pass -DSOURCE_DIR=<source tree>")
endif()

set(allowed_core core)
set(allowed_drivers drivers)
set(allowed_transport transport idl core)
set(allowed_sim sim core drivers)
set(allowed_sim_hil sim core drivers transport idl)
set(allowed_firmware_app firmware_app core drivers transport idl)

set(violations "")
foreach(folder core drivers transport sim firmware_app)
  file(GLOB_RECURSE files LIST_DIRECTORIES false
       ${SOURCE_DIR}/${folder}/*.hpp ${SOURCE_DIR}/${folder}/*.cpp ${SOURCE_DIR}/${folder}/*.h)
  foreach(file ${files})
    file(RELATIVE_PATH rel ${SOURCE_DIR} ${file})
    set(allowed ${allowed_${folder}})
    if(rel MATCHES "^sim/(src|include/swarm/sim)/hil/")
      set(allowed ${allowed_sim_hil})
    endif()
    file(STRINGS ${file} lines REGEX "^[ \t]*#[ \t]*include")
    foreach(line ${lines})
      if(line MATCHES "#[ \t]*include[ \t]*[<\"]swarm/([A-Za-z_]+)/")
        set(used ${CMAKE_MATCH_1})
        if(NOT used IN_LIST allowed)
          string(APPEND violations "\n  ${rel}: ${folder} may not include swarm/${used}/ (${line})")
        endif()
      elseif(folder STREQUAL "core" AND line MATCHES "#[ \t]*include[ \t]*<([^>]+)>")
        # core: standard C++ headers (no '/' and no '.h'), Eigen, and the
        # compiler's SIMD intrinsics headers (x86 *intrin.h, arm_neon.h),
        # which are part of the compiler, not of an OS, and must sit behind
        # an architecture #if with a portable fallback.
        set(header ${CMAKE_MATCH_1})
        if(NOT header MATCHES "^(Eigen|unsupported/Eigen)/" AND NOT header MATCHES "^[a-z]*intrin\\.h$"
           AND NOT header STREQUAL "arm_neon.h" AND (header MATCHES "/" OR header MATCHES "\\.h$"))
          string(APPEND violations "\n  ${rel}: core may not include <${header}> (standard library and Eigen only)")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

# Nothing includes firmware_app except firmware_app.
foreach(folder core drivers transport sim)
  file(GLOB_RECURSE files LIST_DIRECTORIES false ${SOURCE_DIR}/${folder}/*.hpp ${SOURCE_DIR}/${folder}/*.cpp)
  foreach(file ${files})
    file(STRINGS ${file} lines REGEX "swarm/firmware_app/")
    if(lines)
      file(RELATIVE_PATH rel ${SOURCE_DIR} ${file})
      string(APPEND violations "\n  ${rel}: no folder may include firmware_app")
    endif()
  endforeach()
endforeach()

if(violations)
  message(FATAL_ERROR "dependency rules violated:${violations}")
endif()
message(STATUS "dependency rules hold in ${SOURCE_DIR}")
