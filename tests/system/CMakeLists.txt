# Orchestration tests: the protocol and mission state machines in explicit time (no DDS), the
# launcher, and system tests with real processes over DDS (each on its own domain in 60-79).
ipt_gtest(test_estimator_node_loop SOURCES test_estimator_node_loop.cpp LIBS ipt_estimator_loop TIMEOUT 120 LABELS "unit;orchestration")
ipt_gtest(test_mission_machine SOURCES test_mission_machine.cpp LIBS ipt_mission_machine TIMEOUT 60 LABELS "unit;orchestration")
ipt_gtest(test_launch_manifest SOURCES test_launch_manifest.cpp LIBS ipt_launch TIMEOUT 30 LABELS "unit;orchestration")

# Tier 4: real processes over DDS. Each test has its own domain (60-79), a timeout, and stops
# everything it started.
function(ipt_system_test name script domain timeout)
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} ${domain})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "system;orchestration")
endfunction()
ipt_system_test(system_mission_sim mission_sim_test.sh 60 150)
ipt_system_test(system_fault_move_refused fault_move_refused_test.sh 64 90)
ipt_system_test(system_fault_sensor_silent fault_sensor_silent_test.sh 65 90)
ipt_system_test(system_fault_actuator_restart fault_actuator_restart_test.sh 66 240)
# ipt-mission SIGKILLed in ALIGNING, CHARGING, COLLECTING: restarted, it resumes its journal to DONE.
ipt_system_test(system_fault_mission_restart_resumes fault_mission_restart_test.sh 79 400)
ipt_system_test(system_mission_grbl_hwmon mission_grbl_hwmon_test.sh 62 200)
# The fault matrix (issue 12): each of the seven components of the main job killed in ALIGNING,
# CHARGING and COLLECTING and frozen 20 s once (one domain per component, 140-146); every mission
# ends DONE or FAILED with a reason within 60 s, and every reading the node made is archived once.
set(_ipt_fault_domain 140)
foreach(_case actuator:ALIGNING sensor:ALIGNING estimator:ALIGNING mission:CHARGING node-archive:CHARGING node:CHARGING bridge:CHARGING)
  string(REPLACE ":" ";" _parts ${_case})
  list(GET _parts 0 _who)
  list(GET _parts 1 _freeze)
  add_test(NAME system_fault_matrix_${_who} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fault_matrix_test.sh
           ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} ${_ipt_fault_domain} ${_who} ${_freeze})
  set_tests_properties(system_fault_matrix_${_who} PROPERTIES TIMEOUT 480 SKIP_RETURN_CODE 77 LABELS "system;orchestration;fault")
  math(EXPR _ipt_fault_domain "${_ipt_fault_domain} + 1")
endforeach()
ipt_system_test(system_fault_grbl_alarm fault_grbl_alarm_test.sh 63 200)
# The grbl mission homing to the far corner ($23=0, soft limits on).
ipt_system_test(system_mission_grbl_far_home mission_grbl_far_home_test.sh 77 200)
ipt_system_test(system_launch_supervision launch_supervision_test.sh 67 60)
# Restart backoff, budget reset after a stable run, the sd_notify watchdog (a frozen child is killed).
ipt_system_test(system_launch_watchdog_backoff launch_watchdog_backoff_test.sh 78 90)
# Root: state folders created for the service user (or refused with the fix), children as that user.
ipt_system_test(system_launch_state_dirs_user launch_state_dirs_test.sh 76 60)
set_tests_properties(system_launch_state_dirs_user PROPERTIES SKIP_RETURN_CODE 77 LABELS "system;orchestration;root")
ipt_system_test(system_run_sim_mission run_sim_mission_test.sh 68 240)
ipt_system_test(system_characterize characterize_test.sh 69 200)
ipt_system_test(system_mission_sim_on_move mission_sim_on_move_test.sh 61 150)
# ipt-missionctl's option bounds (64), duplicate config keys and over-long ids (78), and its
# bounded, logged wait for a late ipt-mission (0) or none (69).
ipt_system_test(system_missionctl_checks missionctl_checks_test.sh 70 120)
