# ipt_radio: the buried node's radio protocol (frames, CRC, ChirpStack JSON, modem lines, airtime).
# No DDS, no I/O: the bridge, the node simulator, the tests and the fuzzers link it.
add_library(ipt_radio STATIC
  src/frame.cpp
  src/chirpstack.cpp
  src/modem_line.cpp
  src/lora_airtime.cpp)
target_include_directories(ipt_radio PUBLIC include)
target_link_libraries(ipt_radio PUBLIC nlohmann_json::nlohmann_json)

# ipt_field_service: sd_notify for the field-link executables; now the shared ipt_service
# (components/common), kept as a name so ipt/radio/service.hpp and existing links keep working.
find_package(PkgConfig REQUIRED)
add_library(ipt_field_service INTERFACE)
target_include_directories(ipt_field_service INTERFACE include)
target_link_libraries(ipt_field_service INTERFACE ipt_service)

# ipt_field_io: the field link's transports without DDS: MQTT (libmosquitto, with its shared config
# keys) and serial/pty.
pkg_check_modules(IPT_MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(ipt_field_io STATIC src/mqtt.cpp src/mqtt_config.cpp src/serial.cpp)
target_include_directories(ipt_field_io PUBLIC include)
target_link_libraries(ipt_field_io PUBLIC ipt_radio ipt_config PkgConfig::IPT_MOSQUITTO spdlog::spdlog util Threads::Threads)
