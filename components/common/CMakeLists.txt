# ipt_config: declared-once YAML configuration (no DDS).
add_library(ipt_config STATIC src/config.cpp)
target_include_directories(ipt_config PUBLIC include)
target_link_libraries(ipt_config PUBLIC yaml-cpp)

# ipt_service: sd_notify (READY, WATCHDOG, STOPPING) for Type=notify systemd units (no DDS).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPT_SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(ipt_service STATIC src/service.cpp)
target_include_directories(ipt_service PUBLIC include)
target_link_libraries(ipt_service PUBLIC PkgConfig::IPT_SYSTEMD)

# ipt_cli: the command-line convention and logging shared by every executable (no DDS).
add_library(ipt_cli STATIC src/cli.cpp src/log.cpp src/shutdown.cpp src/site.cpp)
target_include_directories(ipt_cli PUBLIC include)
target_compile_definitions(ipt_cli PRIVATE IPT_VERSION_STRING="${IPT_VERSION}" IPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(ipt_cli PUBLIC ipt_config ipt_service CLI11::CLI11 spdlog::spdlog fmt::fmt Threads::Threads)

# ipt_dds: RAII Fast DDS entities created by role profile name.
add_library(ipt_dds STATIC src/dds.cpp)
target_include_directories(ipt_dds PUBLIC include)
target_link_libraries(ipt_dds PUBLIC ipt_idl ipt_cli fastrtps fastcdr)

# ipt_dds_bench: `ipt-bench dds-loop`, the project's round trips against a raw Fast DDS echo.
add_library(ipt_dds_bench STATIC bench/dds_loop.cpp)
target_link_libraries(ipt_dds_bench PUBLIC ipt_dds)

# ipt-dds-probe: publishes or subscribes one topic per QoS role; the smoke tests drive it.
ipt_executable(dds-probe SOURCES apps/dds_probe_main.cpp LIBS ipt_dds)
