# Orchestration tests: the protocol and mission state machines in explicit time (no DDS), the
# launcher, and system tests with real processes over DDS (each on its own domain in 60-79).
ipt_gtest(test_estimator_node_loop SOURCES test_estimator_node_loop.cpp LIBS ipt_estimator_loop TIMEOUT 120 LABELS "unit;orchestration")
ipt_gtest(test_mission_machine SOURCES test_mission_machine.cpp LIBS ipt_mission_machine TIMEOUT 60 LABELS "unit;orchestration")
ipt_gtest(test_launch_manifest SOURCES test_launch_manifest.cpp LIBS ipt_launch TIMEOUT 30 LABELS "unit;orchestration")
