# DDS-Security (the `secure` QoS set, deploy/security/make-pki.sh): real processes, a PKI made at
# test time. Domains 180-189. Skipped (77) where openssl is missing; CI installs it (tests/packages.txt).
function(ipt_security_test name script domain timeout)
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} ${domain})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "system;security" SKIP_RETURN_CODE 77)
endfunction()
# No credentials: not matched, obeyed by nobody (gantry, mission).
ipt_security_test(security_intruder_not_matched_or_obeyed intruder_test.sh 180 120)
# Valid identity, another component's permissions: GantryCommand, MissionCommand, NodeDataAck refused.
ipt_security_test(security_permissions_refuse_foreign_topics permissions_test.sh 181 120)
# Expired certificate or permissions, and an identity from another CA, refused at authentication.
ipt_security_test(security_auth_refuses_expired_and_foreign_ca auth_test.sh 182 120)
# The main job (deploy/sim-local.yaml) on the secure set ends DONE; a plain eavesdropper gets nothing.
ipt_security_test(system_mission_sim_secured mission_sim_secured_test.sh 183 200)
