# Pure-math tier for the IPT physics and the misalignment models. Whole suite < 30 s.
ipt_gtest(test_physics_field SOURCES test_physics_field.cpp LIBS ipt_physics TIMEOUT 60 LABELS unit)
ipt_gtest(test_physics_link SOURCES test_physics_link.cpp LIBS ipt_physics TIMEOUT 60 LABELS unit)
target_compile_definitions(test_physics_link PRIVATE
  IPT_PHYSICS_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../components/physics/config")
ipt_gtest(test_physics_plant SOURCES test_physics_plant.cpp LIBS ipt_physics TIMEOUT 60 LABELS unit)
ipt_gtest(test_physics_models SOURCES test_physics_models.cpp LIBS ipt_model_tool TIMEOUT 60 LABELS unit)
