# Test tiers: unit (pure math), estimator-in-the-loop, component with inline config, and real
# processes over DDS. Each area owns its folder.
foreach(area common physics estimator dds components system field fleet security)
  add_subdirectory(${area})
endforeach()
