# Runs fastddsgen (Debian package "fastddsgen") at build time, writing the
# generated C++ into the build tree only. Generated files are never committed.
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

# swarm_generate_idl(<target> OUTPUT_SUBDIR <dir> IDL_FILES <files...>)
# Creates a static library <target> from the generated sources; consumers
# include "<dir>/<name>.h" (for example <swarm/idl/swarm_messages.h>).
function(swarm_generate_idl target)
  cmake_parse_arguments(ARG "" "OUTPUT_SUBDIR" "IDL_FILES" ${ARGN})
  set(include_root ${CMAKE_CURRENT_BINARY_DIR}/generated)
  set(out_dir ${include_root}/${ARG_OUTPUT_SUBDIR})
  set(sources)
  foreach(idl ${ARG_IDL_FILES})
    get_filename_component(idl_abs ${idl} ABSOLUTE)
    get_filename_component(stem ${idl} NAME_WE)
    set(outputs ${out_dir}/${stem}.h ${out_dir}/${stem}.cxx
                ${out_dir}/${stem}PubSubTypes.h ${out_dir}/${stem}PubSubTypes.cxx)
    add_custom_command(
      OUTPUT ${outputs}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
      COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -d ${out_dir} ${idl_abs}
      DEPENDS ${idl_abs}
      COMMENT "fastddsgen ${stem}.idl"
      VERBATIM)
    list(APPEND sources ${out_dir}/${stem}.cxx ${out_dir}/${stem}PubSubTypes.cxx)
  endforeach()
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} SYSTEM PUBLIC ${include_root})
  target_link_libraries(${target} PUBLIC fastcdr fastrtps)
  # Generated code is not ours to keep warning-free.
  target_compile_options(${target} PRIVATE -w)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
