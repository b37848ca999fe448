# The ipt-estimator DDS node (orchestration). Added by components/estimator/CMakeLists.txt.
# ipt_estimator_loop: the measurement protocol state machine (no DDS), tested with a fake outbox.
add_library(ipt_estimator_loop STATIC src/alignment_loop.cpp src/node_config.cpp)
target_include_directories(ipt_estimator_loop PUBLIC include)
target_link_libraries(ipt_estimator_loop PUBLIC ipt_estimator ipt_config spdlog::spdlog)
target_link_libraries(ipt_estimator_loop PUBLIC ipt_physics)

# ipt_estimator_node: the DDS wiring.
add_library(ipt_estimator_node STATIC src/estimator_node.cpp)
target_link_libraries(ipt_estimator_node PUBLIC ipt_estimator_loop ipt_dds)

ipt_executable(estimator SOURCES apps/estimator_main.cpp LIBS ipt_estimator_node)
