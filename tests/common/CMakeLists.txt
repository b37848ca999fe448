ipt_gtest(test_common_config SOURCES config_test.cpp LIBS ipt_config LABELS unit)

# Every executable in build/bin follows the command-line convention (help, version, 64, 78).
add_test(NAME cli_convention_all_executables
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_convention_test.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(cli_convention_all_executables PROPERTIES TIMEOUT 120 LABELS "component")
