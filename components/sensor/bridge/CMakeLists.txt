# ipt_bridge_core: bridge logic and its SQLite custody store; no DDS (unit-tested directly).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPT_SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
add_library(ipt_bridge_core STATIC src/sqlite.cpp src/bridge_store.cpp src/bridge_core.cpp src/voltage_desk.cpp)
target_include_directories(ipt_bridge_core PUBLIC include)
target_link_libraries(ipt_bridge_core PUBLIC ipt_radio PkgConfig::IPT_SQLITE3 spdlog::spdlog)

# ipt_bridge_app: radio backends (serial, MQTT) and DDS wiring of ipt-bridge and ipt-node-archive.
add_library(ipt_bridge_app STATIC src/bridge_app.cpp src/archive_app.cpp)
target_include_directories(ipt_bridge_app PUBLIC include)
target_link_libraries(ipt_bridge_app PUBLIC ipt_bridge_core ipt_field_io ipt_field_service ipt_dds)

ipt_executable(bridge SOURCES apps/bridge_main.cpp LIBS ipt_bridge_app)
ipt_executable(node-archive SOURCES apps/archive_main.cpp LIBS ipt_bridge_app)
