if(NOT TARGET ipt_physics)
  message(WARNING "components/sensor: ipt_physics (the plant) is missing; ipt-sensor is not built")
  return()
endif()

# ipt_sensor: sensor drivers (plant twin, hwmon/IIO sysfs) and the measurement protocol. No DDS.
add_library(ipt_sensor STATIC
  src/sim_sensor.cpp
  src/hwmon_sensor.cpp
  src/measurement_desk.cpp
  src/plant_source.cpp
  src/sensor_config.cpp)
target_include_directories(ipt_sensor PUBLIC include)
target_link_libraries(ipt_sensor PUBLIC ipt_config ipt_physics fmt::fmt)

# ipt_sensor_node: the DDS wiring of ipt-sensor.
add_library(ipt_sensor_node STATIC node/sensor_node.cpp)
target_link_libraries(ipt_sensor_node PUBLIC ipt_sensor ipt_dds ipt_cli)

ipt_executable(sensor SOURCES apps/sensor_main.cpp LIBS ipt_sensor_node)
ipt_executable(sysfs-feeder SOURCES apps/sysfs_feeder_main.cpp LIBS ipt_sensor ipt_dds ipt_cli)

# The field-link helper's parts live in radio/, bridge/ and node_sim/ with their own CMakeLists.txt.
foreach(sub radio bridge node_sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
