# ipt_node_sim: the simulated buried node (battery, store, channel, upload protocol); no DDS.
add_library(ipt_node_sim STATIC src/node_store.cpp src/sim_node.cpp src/voltage_source.cpp)
target_include_directories(ipt_node_sim PUBLIC include)
target_link_libraries(ipt_node_sim PUBLIC ipt_radio ipt_config spdlog::spdlog)
if(TARGET ipt_physics)
  target_link_libraries(ipt_node_sim PUBLIC ipt_physics)
  target_compile_definitions(ipt_node_sim PRIVATE IPT_NODE_SIM_HAVE_PLANT=1)
endif()

# ipt_node_sim_app: config schema, radio backends and DDS wiring of ipt-node-sim.
add_library(ipt_node_sim_app STATIC src/node_sim_app.cpp)
target_include_directories(ipt_node_sim_app PUBLIC include)
target_link_libraries(ipt_node_sim_app PUBLIC ipt_node_sim ipt_field_io ipt_field_service ipt_dds)

ipt_executable(node-sim SOURCES apps/node_sim_main.cpp LIBS ipt_node_sim_app)
