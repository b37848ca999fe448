# ipt_actuator: gantry drivers (sim twin, GRBL 1.1 over serial), GRBL protocol, command
# bookkeeping. No DDS headers.
add_library(ipt_actuator STATIC
  src/grbl_protocol.cpp
  src/serial_port.cpp
  src/sim_gantry.cpp
  src/grbl_gantry.cpp
  src/gantry_controller.cpp
  src/actuator_config.cpp
  src/fake_grbl.cpp)
target_include_directories(ipt_actuator PUBLIC include)
target_link_libraries(ipt_actuator PUBLIC ipt_config spdlog::spdlog fmt::fmt)

# ipt_actuator_node: the DDS wiring of ipt-actuator.
add_library(ipt_actuator_node STATIC node/actuator_node.cpp)
target_link_libraries(ipt_actuator_node PUBLIC ipt_actuator ipt_dds ipt_cli)

ipt_executable(actuator SOURCES apps/actuator_main.cpp LIBS ipt_actuator_node)
ipt_executable(fake-grbl SOURCES apps/fake_grbl_main.cpp LIBS ipt_actuator ipt_cli util)
