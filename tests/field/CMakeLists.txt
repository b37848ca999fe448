# Field link tests: radio protocol (tier 1), node simulator and bridge (tier 3), real processes over
# DDS, MQTT and ptys (tier 4), and the root-only multi-host network-namespace test.
if(TARGET ipt_radio)
  ipt_gtest(test_field_radio SOURCES radio_test.cpp LIBS ipt_radio LABELS "unit;field")
endif()
if(TARGET ipt_node_sim_app)
  ipt_gtest(test_field_node_sim SOURCES node_sim_test.cpp LIBS ipt_node_sim_app LABELS "unit;field")
endif()
if(TARGET ipt_bridge_core)
  ipt_gtest(test_field_bridge_core SOURCES bridge_core_test.cpp LIBS ipt_bridge_core LABELS "field")
endif()
if(TARGET ipt_idl)
  ipt_gtest(test_field_qos_latency SOURCES qos_latency_test.cpp LIBS ipt_idl fastrtps fastcdr TIMEOUT 170 LABELS "field;dds")
  target_compile_definitions(test_field_qos_latency PRIVATE
    IPT_FIELD_PROFILES_PATH="${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml")
endif()

# Process tests (tier 4). Domains 80-99 belong to the field link tests.
set(_field_bin ${CMAKE_BINARY_DIR}/bin)
set(_field_profiles ${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml)
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive)
  add_test(NAME field_link_serial
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/field_link_serial_test.sh ${_field_bin} ${_field_profiles} 82)
  set_tests_properties(field_link_serial PROPERTIES TIMEOUT 180 LABELS "field")
endif()
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive)
  # Power cut of the archive right after acks: its WAL cut at the last fsync (strace) holds every
  # reading the node deleted (synchronous=FULL; with NORMAL it would hold none).
  add_test(NAME field_archive_power_cut_acked_readings_on_disk
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/archive_power_cut_test.sh ${_field_bin} ${_field_profiles} 88)
  set_tests_properties(field_archive_power_cut_acked_readings_on_disk PROPERTIES TIMEOUT 150 LABELS "field"
                       SKIP_RETURN_CODE 77)
  # The archive on a full disk (a 4 MB tmpfs, root): stays up, acks nothing, recovers alone.
  add_test(NAME field_archive_disk_full_recovers
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/archive_disk_full_test.sh ${_field_bin} ${_field_profiles} 81)
  set_tests_properties(field_archive_disk_full_recovers PROPERTIES TIMEOUT 150 LABELS "field;root"
                       SKIP_RETURN_CODE 77)
  # The bridge's custody store on a full disk (root): stays up, keeps and acks nothing, recovers.
  add_test(NAME field_bridge_disk_full_recovers
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bridge_disk_full_test.sh ${_field_bin} ${_field_profiles} 91)
  set_tests_properties(field_bridge_disk_full_recovers PROPERTIES TIMEOUT 150 LABELS "field;root"
                       SKIP_RETURN_CODE 77)
endif()
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive)
  add_test(NAME field_link_mqtt
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/field_link_mqtt_test.sh ${_field_bin} ${_field_profiles} 83)
  set_tests_properties(field_link_mqtt PROPERTIES TIMEOUT 180 LABELS "field")
endif()
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive)
  # TLS with client certificates and a password file (openssl, mosquitto_passwd at test time),
  # a refused password, an untrusted broker, configs that can never work, oversized messages.
  add_test(NAME field_mqtt_auth_tls_limits
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mqtt_auth_tls_test.sh ${_field_bin} ${_field_profiles} 87 ${CMAKE_SOURCE_DIR})
  set_tests_properties(field_mqtt_auth_tls_limits PROPERTIES TIMEOUT 240 LABELS "field" SKIP_RETURN_CODE 77)
endif()
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive)
  add_test(NAME field_netns_outage
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/field_netns_test.sh ${_field_bin} 84 60)
  set_tests_properties(field_netns_outage PROPERTIES TIMEOUT 200 LABELS "field;root" SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE)
endif()
if(TARGET ipt-dds-probe)
  # Set "field" uses no multicast: 0 packets to 224.0.0.0/4 counted in 4 namespaces, no socket in
  # 239.255.0.1, the discovery-server wrapper on its domain's port; the exchange still works.
  add_test(NAME field_netns_no_multicast
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/field_netns_no_multicast_test.sh ${_field_bin} ${CMAKE_SOURCE_DIR} 89)
  set_tests_properties(field_netns_no_multicast PROPERTIES TIMEOUT 120 LABELS "field;root" SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE)
endif()
if(TARGET ipt-bridge AND TARGET ipt-node-sim AND TARGET ipt-node-archive AND TARGET ipt-mission AND TARGET ipt-fleet
   AND TARGET ipt-launch)
  # docs/field-link.md's "Try it with the twins" lines, read from the doc and run in 4 namespaces.
  add_test(NAME field_netns_mission
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/field_netns_mission_test.sh ${_field_bin} 85)
  set_tests_properties(field_netns_mission PROPERTIES TIMEOUT 600 LABELS "field;root" SKIP_RETURN_CODE 77
                       RUN_SERIAL TRUE)
endif()

# A short libFuzzer run of both targets on every test run (the full 1,000,000-input run is
# `tests/field/fuzz/run_fuzz.sh`, see docs/field-link.md). Only when clang++ is installed.
find_program(IPT_FIELD_CLANGXX clang++)
if(IPT_FIELD_CLANGXX)
  add_test(NAME field_fuzz_smoke
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh 50000 ${CMAKE_BINARY_DIR}/field-fuzz)
  set_tests_properties(field_fuzz_smoke PROPERTIES TIMEOUT 600 LABELS "field;fuzz")
endif()
if(TARGET ipt-node-archive)
  add_test(NAME field_sd_notify
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sd_notify_test.sh ${_field_bin} ${_field_profiles} 86)
  set_tests_properties(field_sd_notify PROPERTIES TIMEOUT 60 LABELS "field")
endif()
