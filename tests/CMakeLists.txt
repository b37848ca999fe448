# Test tiers: unit (pure math), estimator-in-the-loop, component with inline config, and real
# processes over DDS. Each area owns its folder.
foreach(area common physics estimator dds components system field fleet security)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
