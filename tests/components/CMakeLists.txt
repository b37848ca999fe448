# Component tests: drivers, protocol and real processes over DDS and a pty. One block per test.
set(IPT_TEST_DEFS IPT_BIN_DIR="${CMAKE_BINARY_DIR}/bin" IPT_PROFILES="${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml")

# GRBL 1.1 status-line parser and protocol helpers (pure, no I/O).
ipt_gtest(test_components_grbl_protocol SOURCES grbl_protocol_test.cpp LIBS ipt_actuator LABELS unit)

# The fake GRBL's protocol engine in-process (limit alarm, lockout, realtime bytes, reset).
ipt_gtest(test_components_grbl_fake SOURCES grbl_fake_test.cpp LIBS ipt_actuator LABELS unit)

# Gantry controller over the sim twin: refusals, duplicates, dwell, failure knobs.
ipt_gtest(test_components_actuator_controller SOURCES actuator_controller_test.cpp LIBS ipt_actuator LABELS unit)

# grbl driver against ipt-fake-grbl on a real pty.
ipt_gtest(test_components_grbl_driver SOURCES grbl_driver_test.cpp LIBS ipt_actuator TIMEOUT 60 LABELS component)
target_compile_definitions(test_components_grbl_driver PRIVATE ${IPT_TEST_DEFS})
add_dependencies(test_components_grbl_driver ipt-fake-grbl)

# The sensor tests need ipt_sensor (which needs the physics plant).
if(NOT TARGET ipt_sensor)
  return()
endif()

# hwmon/IIO driver against fake sysfs trees in a temp folder.
ipt_gtest(test_components_hwmon_sensor SOURCES hwmon_sensor_test.cpp LIBS ipt_sensor LABELS unit)

# Measurement protocol and sim sensor failure knobs.
ipt_gtest(test_components_sensor_measurement SOURCES sensor_measurement_test.cpp LIBS ipt_sensor LABELS unit)

# ipt-actuator / ipt-sensor / ipt-fake-grbl / ipt-sysfs-feeder as processes over DDS (domains 41-47).
ipt_gtest(test_components_actuator_sensor_dds SOURCES actuator_sensor_dds_test.cpp LIBS ipt_dds TIMEOUT 90 LABELS dds)
target_compile_definitions(test_components_actuator_sensor_dds PRIVATE ${IPT_TEST_DEFS})
add_dependencies(test_components_actuator_sensor_dds ipt-actuator ipt-sensor ipt-fake-grbl ipt-sysfs-feeder)

