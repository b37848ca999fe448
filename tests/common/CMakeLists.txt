ipt_gtest(test_common_config SOURCES config_test.cpp LIBS ipt_config LABELS unit)

# Every shipped config in deploy/configs/ validates against the schema of the component that reads
# it (each key exists, types and ranges hold); a config mapped to no component fails.
add_test(NAME common_shipped_configs_valid
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shipped_configs_test.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/configs)
set_tests_properties(common_shipped_configs_valid PROPERTIES TIMEOUT 60 LABELS component)

# Every executable in build/bin follows the command-line convention (help, version, 64, 78).
add_test(NAME cli_convention_all_executables
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_convention_test.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(cli_convention_all_executables PROPERTIES TIMEOUT 120 LABELS "component")

# Every component's executable speaks sd_notify as its Type=notify unit expects (READY, WATCHDOG
# at half of WATCHDOG_USEC, STOPPING on SIGTERM). Domains 120-129 belong to these tests.
function(ipt_sd_notify_test name domain)
  if(TARGET ipt-${name})
    add_test(NAME common_sd_notify_${name}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sd_notify_test.py ${CMAKE_BINARY_DIR}/bin/ipt-${name} --
              --profiles ${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml --domain ${domain} --log-level warn ${ARGN})
    set_tests_properties(common_sd_notify_${name} PROPERTIES TIMEOUT 60 LABELS "component")
  endif()
endfunction()
ipt_sd_notify_test(actuator 120)
ipt_sd_notify_test(sensor 121)
ipt_sd_notify_test(estimator 122)
ipt_sd_notify_test(mission 123)
# @WORK@ is the test's temporary directory; port 0 lets the kernel pick a free dashboard port.
ipt_sd_notify_test(fleet 124 run --port 0 --db @WORK@/fleet-history.sqlite)

# deploy/systemd: every unit passes systemd-analyze verify (ExecStart at the built executables) and
# rates below 4.0 in systemd-analyze security; sysusers/tmpfiles files make ipt and its dirs.
# Skips (77) where systemd's tools are absent (Debian package systemd, in tests/packages.txt).
add_test(NAME common_systemd_units_verify_and_security
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_units_test.sh ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_SOURCE_DIR}/deploy/systemd 4.0)
set_tests_properties(common_systemd_units_verify_and_security PROPERTIES TIMEOUT 120 LABELS "component"
                     SKIP_RETURN_CODE 77)

# The same units really run under systemd (PID 1 of its own namespaces, the host untouched): READY,
# no restart over 2.5 watchdog periods, no capabilities, data flowing, clean stop. Root; skips (77)
# without root/unshare/systemd or where systemd is PID 1. Domain 128 and discovery port 11928.
add_test(NAME common_systemd_sandbox_units_run
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd_sandbox_test.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} 128 11928)
set_tests_properties(common_systemd_sandbox_units_run PROPERTIES TIMEOUT 180 LABELS "system;root"
                     SKIP_RETURN_CODE 77)

# The site file (deploy/site.env): parser (tier 1), and every executable, the launcher and the
# discovery-server wrapper refusing a bad one with 78 (tier 3; the unroutable-server case needs
# root for a network namespace without routes, skipped otherwise). Domain 129.
ipt_gtest(test_common_site SOURCES site_test.cpp LIBS ipt_cli LABELS unit)
add_test(NAME common_site_file_refusals
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/site_file_test.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} 129)
set_tests_properties(common_site_file_refusals PROPERTIES TIMEOUT 120 LABELS "component")

# Every registered test carries a tier label (unit, loop, component, dds, system, ...), so
# `tests/run.sh -L unit` selects whole tiers: checked on the build tree's own test list.
add_test(NAME common_tests_have_tier_labels
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_labels_test.py ${CMAKE_BINARY_DIR})
set_tests_properties(common_tests_have_tier_labels PROPERTIES TIMEOUT 60 LABELS unit)
