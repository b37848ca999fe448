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
