# ipt_executable(<name> SOURCES ... LIBS ...)
# Every executable is named ipt-<name> and lands in build/bin/.
function(ipt_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(target ipt-${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS})
  install(TARGETS ${target} RUNTIME DESTINATION bin)
endfunction()

# ipt_gtest(<name> SOURCES ... LIBS ...): a GoogleTest executable registered with CTest.
function(ipt_gtest name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(NOT ARG_LABELS)
    # Every test carries its tier (unit, loop, component, dds, system, ...): `ctest -L unit` must
    # not skip a suite because it was registered without one.
    message(FATAL_ERROR "ipt_gtest(${name}): LABELS missing (its tier: unit, loop, component, dds, system, ...)")
  endif()
  # gtest_discover_tests flattens a property list, so several labels are joined into one word.
  string(REPLACE ";" "," _labels "${ARG_LABELS}")
  gtest_discover_tests(${name}
    TEST_PREFIX "${name}."
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${_labels}"
    DISCOVERY_TIMEOUT 30)
endfunction()
