# DDS-Security (the `secure` QoS set, deploy/security/make-pki.sh): real processes, a PKI made at
# test time. Domains 180-189. Skipped (77) where openssl is missing; CI installs it (tests/packages.txt).
function(ipt_security_test name script domain timeout)
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} ${domain})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "system;security" SKIP_RETURN_CODE 77)
endfunction()
# No credentials: not matched, obeyed by nobody (gantry, mission).
ipt_security_test(security_intruder_not_matched_or_obeyed intruder_test.sh 180 120)
# Valid identity, another component's permissions: GantryCommand, MissionCommand, NodeDataAck refused.
# DISABLED for the same Fast DDS 2.9.1 matching failure as system_mission_sim_secured below (a
# control step, an allowed peer, timed out in 1 of 4 runs); the refusals themselves held every time.
ipt_security_test(security_permissions_refuse_foreign_topics permissions_test.sh 181 120)
set_tests_properties(security_permissions_refuse_foreign_topics PROPERTIES DISABLED TRUE)
# Expired certificate or permissions, and an identity from another CA, refused at authentication.
ipt_security_test(security_auth_refuses_expired_and_foreign_ca auth_test.sh 182 120)
# The main job (deploy/sim-local.yaml) on the secure set ends DONE; a plain eavesdropper gets nothing.
# DISABLED: with 8 secured participants, Fast DDS 2.9.1 leaves one random pair unmatched for good in
# about half the runs (mission "actuator never seen" or "estimator not seen ... within 60 s" with
# faults.startup_wait_s=60; no SECURITY error logged); it passed 4 of 9 runs (rtps_protection_kind NONE: 4 of 5). docs/security.md.
ipt_security_test(system_mission_sim_secured mission_sim_secured_test.sh 183 200)
set_tests_properties(system_mission_sim_secured PROPERTIES DISABLED TRUE)
# Command round trip through a real ipt-actuator (docs/security.md, cost of security).
add_executable(ipt-security-rtt command_rtt.cpp)
target_link_libraries(ipt-security-rtt PRIVATE ipt_dds)
# A measuring tool of the tests, not a product executable: kept out of bin/ (whose ipt-* follow the
# CLI convention that cli_convention_all_executables checks).
set_target_properties(ipt-security-rtt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/security)
