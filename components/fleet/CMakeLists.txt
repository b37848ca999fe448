# Fleet monitoring: ipt-fleet (monitor, dashboard, history, status view), ipt-fleet-sim (many
# simulated vehicles and nodes), ipt-fleet-bench (lag and memory with a big simulated fleet).
find_package(SQLite3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The web front's TLS (http.tls_cert_file) and the constant-time token check (libssl-dev).
find_package(OpenSSL REQUIRED)

# The dashboard's files are compiled into the binary: no install paths, no run-time downloads.
set(_web_files index.html app.js style.css)
set(_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
string(REPLACE ";" "," _web_list "${_web_files}")
set(_web_deps)
foreach(f ${_web_files})
  list(APPEND _web_deps ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
add_custom_command(
  OUTPUT ${_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_web_cpp} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web
          -DFILES=${_web_list} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${_web_deps} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the fleet dashboard"
  VERBATIM)

# Records, history, in-memory view, metrics, simulator: no DDS, no HTTP.
add_library(ipt_fleet_core STATIC
  src/records.cpp
  src/store.cpp
  src/monitor_core.cpp
  src/metrics.cpp
  src/ingest.cpp
  src/sim.cpp
  src/status_view.cpp)
target_include_directories(ipt_fleet_core PUBLIC include)
target_link_libraries(ipt_fleet_core PUBLIC ipt_config ipt_cli SQLite::SQLite3 nlohmann_json::nlohmann_json
  spdlog::spdlog Threads::Threads)

# The web side: dashboard, JSON API, /metrics.
add_library(ipt_fleet_http STATIC src/http_server.cpp ${_web_cpp})
target_include_directories(ipt_fleet_http PUBLIC include)
target_link_libraries(ipt_fleet_http PUBLIC ipt_fleet_core PkgConfig::CPP_HTTPLIB OpenSSL::SSL OpenSSL::Crypto)

# DDS wiring of the monitor and the simulator.
add_library(ipt_fleet_dds STATIC src/dds_adapter.cpp src/monitor.cpp src/sim_runner.cpp)
target_include_directories(ipt_fleet_dds PUBLIC include)
target_link_libraries(ipt_fleet_dds PUBLIC ipt_fleet_http ipt_dds)

ipt_executable(fleet SOURCES apps/fleet_main.cpp LIBS ipt_fleet_dds)
ipt_executable(fleet-sim SOURCES apps/fleet_sim_main.cpp LIBS ipt_fleet_dds)
ipt_executable(fleet-bench SOURCES apps/fleet_bench_main.cpp LIBS ipt_fleet_dds)
