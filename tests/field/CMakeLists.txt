# Field link tests: radio protocol (tier 1), node simulator and bridge (tier 3), real processes over
# DDS, MQTT and ptys (tier 4), and the root-only multi-host network-namespace test.
if(TARGET ipt_radio)
  ipt_gtest(test_field_radio SOURCES radio_test.cpp LIBS ipt_radio LABELS "unit;field")
endif()
