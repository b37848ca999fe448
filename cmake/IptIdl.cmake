# ipt_idl_library(<target> FILES a.idl b.idl ...)
#
# Runs fastddsgen once on an explicit list of IDL files at build time, into the build tree, and
# wraps the generated sources in one library target. Nothing generated lands in the source tree.
# One invocation for all files, because fastddsgen regenerates included files (common.idl) for
# every file that includes them, and parallel invocations would race on those outputs.
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

function(ipt_idl_library target)
  cmake_parse_arguments(ARG "" "" "FILES" ${ARGN})
  set(out_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
  file(MAKE_DIRECTORY ${out_dir})
  set(idl_paths "")
  set(outputs "")
  set(sources "")
  foreach(idl ${ARG_FILES})
    get_filename_component(stem ${idl} NAME_WE)
    list(APPEND idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${idl})
    list(APPEND outputs ${out_dir}/${stem}.h ${out_dir}/${stem}.cxx
                        ${out_dir}/${stem}PubSubTypes.h ${out_dir}/${stem}PubSubTypes.cxx)
    list(APPEND sources ${out_dir}/${stem}.cxx ${out_dir}/${stem}PubSubTypes.cxx)
  endforeach()
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -cs -d ${out_dir} -I ${CMAKE_CURRENT_SOURCE_DIR}
            ${idl_paths}
    DEPENDS ${idl_paths}
    COMMENT "fastddsgen: ${ARG_FILES}"
    VERBATIM)
  add_library(${target} STATIC ${sources})
  # Generated code is not ours to warn about.
  target_compile_options(${target} PRIVATE -w)
  target_include_directories(${target} SYSTEM PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC fastcdr fastrtps)
endfunction()
