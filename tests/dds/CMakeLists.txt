# Tier 4 smoke: real DDS participants in separate processes, one per QoS role, plus a late joiner.
set(_profiles ${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml)
set(_domain 11)
foreach(role stream command state)
  add_test(NAME dds_smoke_${role}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh ${CMAKE_BINARY_DIR}/bin ${_profiles} ${role} ${_domain})
  set_tests_properties(dds_smoke_${role} PROPERTIES TIMEOUT 60 LABELS "dds")
  math(EXPR _domain "${_domain} + 1")
endforeach()
add_test(NAME dds_smoke_state_late_joiner
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh ${CMAKE_BINARY_DIR}/bin ${_profiles} state ${_domain} late)
set_tests_properties(dds_smoke_state_late_joiner PROPERTIES TIMEOUT 60 LABELS "dds")

# Every role of both QoS sets of the profiles file carries more keyed instances than Fast DDS's
# default of 10 (domains 130-139).
set(_domain 130)
set(_port 11901)
foreach(_set default field)
  foreach(role stream command state field_link)
    add_test(NAME dds_instances_${_set}_${role}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/instances_test.sh ${CMAKE_BINARY_DIR}/bin
              ${_profiles} ${_set} ${role} ${_domain} 300 ${_port})
    set_tests_properties(dds_instances_${_set}_${role} PROPERTIES TIMEOUT 90 LABELS "dds" SKIP_RETURN_CODE 77)
    math(EXPR _domain "${_domain} + 1")
    math(EXPR _port "${_port} + 1")
  endforeach()
endforeach()

# ipt-bench dds-loop, 50 rounds: every round trip answered, the table printed, nothing left running.
if(TARGET ipt-bench)
  add_test(NAME bench_dds_loop_short
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/dds_loop_smoke_test.sh ${CMAKE_BINARY_DIR}/bin ${_profiles} 147)
  set_tests_properties(bench_dds_loop_short PROPERTIES TIMEOUT 150 LABELS "bench;dds")
endif()
