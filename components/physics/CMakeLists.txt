# ipt_physics: the IPT link physics (eqs. 1-8), the plant simulator, the sweep format, the
# empirical model and the SignalModel implementations. Eigen + yaml-cpp (via ipt_config); no DDS.
add_library(ipt_physics STATIC
  src/loop_field.cpp
  src/receiver_flux.cpp
  src/ipt_link.cpp
  src/bilinear_table.cpp
  src/plant.cpp
  src/sweep.cpp
  src/fourier_fit.cpp
  src/numerical_model.cpp
  src/empirical_model.cpp
  src/model_factory.cpp)
target_include_directories(ipt_physics PUBLIC include)
target_link_libraries(ipt_physics PUBLIC ipt_config Eigen3::Eigen yaml-cpp)
target_compile_definitions(ipt_physics PRIVATE IPT_PHYSICS_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# ipt_model_tool: the report/plots and the subcommand bodies of ipt-model.
add_library(ipt_model_tool STATIC src/model_report.cpp src/model_tool.cpp)
target_include_directories(ipt_model_tool PUBLIC include)
target_link_libraries(ipt_model_tool PUBLIC ipt_physics)

ipt_executable(model SOURCES apps/model_main.cpp LIBS ipt_model_tool ipt_cli)
