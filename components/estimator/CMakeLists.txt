# ipt_estimator: particle filters, lookup tables, next-pose planners and the step-by-step
# AlignmentSession. Pure computation: no DDS, no config files (the node and the benchmark map
# their YAML onto SessionConfig).
add_library(ipt_estimator STATIC
  src/signal_table.cpp
  src/resampling.cpp
  src/particle_filter.cpp
  src/planner.cpp
  src/alignment_session.cpp
)
target_include_directories(ipt_estimator PUBLIC include)
target_link_libraries(ipt_estimator PUBLIC Eigen3::Eigen)
# Only the model seam's header (ipt/model/signal_model.hpp, owned by physics) is needed: the
# filter never links a concrete model.
target_include_directories(ipt_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../physics/include)
# The weight-update kernel is the hot loop; -O3 lets GCC unroll and vectorise it fully.
set_source_files_properties(src/particle_filter.cpp PROPERTIES COMPILE_OPTIONS "-O3")

# ipt_estimator_sim: estimator-in-the-loop trials against a World the estimator cannot see
# (used by ipt-bench and the in-the-loop tests).
add_library(ipt_estimator_sim STATIC sim/src/trial.cpp)
target_include_directories(ipt_estimator_sim PUBLIC sim/include)
target_link_libraries(ipt_estimator_sim PUBLIC ipt_estimator)

# ipt_estimator_bench: the alignment benchmark on the plant (needs the physics component) and the
# compute benchmark; ipt-bench is its thin main.
if(TARGET ipt_physics)
  add_library(ipt_estimator_bench STATIC bench/src/scenario.cpp bench/src/align.cpp bench/src/update.cpp)
  target_include_directories(ipt_estimator_bench PUBLIC bench/include)
  target_link_libraries(ipt_estimator_bench PUBLIC ipt_estimator_sim ipt_physics ipt_config
                        PRIVATE nlohmann_json::nlohmann_json)
  ipt_executable(bench SOURCES bench/main.cpp LIBS ipt_estimator_bench ipt_dds_bench ipt_cli)
endif()

# The DDS node (ipt-estimator) is owned by the node teammate.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node/CMakeLists.txt)
  add_subdirectory(node)
endif()
