# Fleet monitor tests: history and view (unit), simulator determinism, HTTP error handling, and
# real processes over DDS (restart without loss, headless-Chromium dashboard, short benchmark).
ipt_gtest(test_fleet_store SOURCES store_test.cpp LIBS ipt_fleet_core LABELS unit)
ipt_gtest(test_fleet_core SOURCES core_test.cpp LIBS ipt_fleet_core LABELS unit)
ipt_gtest(test_fleet_sim SOURCES sim_test.cpp LIBS ipt_fleet_core LABELS unit)
ipt_gtest(test_fleet_http SOURCES http_test.cpp LIBS ipt_fleet_http LABELS component)
ipt_gtest(test_fleet_metrics SOURCES metrics_test.cpp LIBS ipt_fleet_core LABELS unit)

find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(_bin ${CMAKE_BINARY_DIR}/bin)
  set(_profiles ${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml)
  # Domains 100-119 belong to the fleet tests.
  add_test(NAME fleet_restart_no_loss
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/restart_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 101 --workdir ${CMAKE_CURRENT_BINARY_DIR}/restart)
  # Its own waits add up to 365 s at worst (typical run 90 s): they time out first, with the logs.
  set_tests_properties(fleet_restart_no_loss PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1 TIMEOUT 420 LABELS "system")
  add_test(NAME fleet_browser_dashboard
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 102 --workdir ${CMAKE_CURRENT_BINARY_DIR}/browser)
  set_tests_properties(fleet_browser_dashboard PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1 TIMEOUT 240 LABELS "system")
  # /healthz 503 while the history cannot be committed (a 4 MB tmpfs filled up; root), and recovery.
  add_test(NAME fleet_store_disk_full_healthz
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/disk_full_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 110 --workdir ${CMAKE_CURRENT_BINARY_DIR}/disk_full)
  set_tests_properties(fleet_store_disk_full_healthz PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1 TIMEOUT 150
                       LABELS "system;root" SKIP_RETURN_CODE 77)
  add_test(NAME fleet_status_cli
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/status_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 103 --workdir ${CMAKE_CURRENT_BINARY_DIR}/status)
  set_tests_properties(fleet_status_cli PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1 TIMEOUT 120 LABELS "system")
  # docs/fleet.md's instance limits are the ones deploy/qos/profiles.xml sets (no processes).
  add_test(NAME fleet_docs_resource_limits_match_profiles
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs_limits_test.py ${CMAKE_SOURCE_DIR})
  set_tests_properties(fleet_docs_resource_limits_match_profiles PROPERTIES TIMEOUT 30 LABELS "unit")
  # /metrics passes promtool check metrics twice, and no counter/bucket/_sum/_count falls between.
  add_test(NAME fleet_metrics_promtool_and_monotonic
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 105 --workdir ${CMAKE_CURRENT_BINARY_DIR}/metrics)
  set_tests_properties(fleet_metrics_promtool_and_monotonic PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1
                       TIMEOUT 120 LABELS "system" SKIP_RETURN_CODE 77)
  # The web front under attack, one real monitor per case: 256 slowloris + 256 idle connections
  # (/healthz p50/p99 printed, p99 < 200 ms), a request flood and a connection cap, malformed and
  # oversized requests (4xx with a JSON error, never 5xx); and its bearer token and TLS access.
  set(_web_domain 106)
  foreach(_case slowloris flood bad_requests)
    add_test(NAME fleet_web_security_${_case}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/web_security_test.py ${_case}
              --bin ${_bin} --profiles ${_profiles} --domain ${_web_domain}
              --workdir ${CMAKE_CURRENT_BINARY_DIR}/web_${_case})
    set_tests_properties(fleet_web_security_${_case} PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1
                         TIMEOUT 180 LABELS "system")
    math(EXPR _web_domain "${_web_domain} + 1")
  endforeach()
  add_test(NAME fleet_web_auth_token_tls
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/web_auth_test.py
            --bin ${_bin} --profiles ${_profiles} --domain 109 --workdir ${CMAKE_CURRENT_BINARY_DIR}/web_auth)
  set_tests_properties(fleet_web_auth_token_tls PROPERTIES ENVIRONMENT PYTHONDONTWRITEBYTECODE=1
                       TIMEOUT 240 LABELS "system" SKIP_RETURN_CODE 77)
endif()
# The full-size fleet (50 vehicles, 500 nodes) for a short run; docs/fleet.md has a long one.
add_test(NAME fleet_bench_short
  COMMAND ${CMAKE_BINARY_DIR}/bin/ipt-fleet-bench --domain 104 --duration-s 30
          --profiles ${CMAKE_SOURCE_DIR}/deploy/qos/profiles.xml
          --config ${CMAKE_CURRENT_SOURCE_DIR}/bench_short.yaml)
set_tests_properties(fleet_bench_short PROPERTIES TIMEOUT 180 LABELS "bench")
