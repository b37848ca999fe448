# ipt_mission_machine: the mission state machine (no DDS), tested with a fake outbox.
add_library(ipt_mission_machine STATIC src/mission_machine.cpp src/mission_config.cpp src/mission_journal.cpp)
target_include_directories(ipt_mission_machine PUBLIC include)
target_link_libraries(ipt_mission_machine PUBLIC ipt_config spdlog::spdlog PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(ipt_mission_machine PUBLIC ipt_physics)

# ipt_mission_node: DDS wiring.
add_library(ipt_mission_node STATIC src/mission_node.cpp)
target_link_libraries(ipt_mission_node PUBLIC ipt_mission_machine ipt_dds)

ipt_executable(mission SOURCES apps/mission_main.cpp LIBS ipt_mission_node)
# missionctl checks its options with the mission's own bounds (ipt/mission/command_check.hpp).
ipt_executable(missionctl SOURCES apps/missionctl_main.cpp LIBS ipt_dds ipt_mission_machine nlohmann_json::nlohmann_json)
