# ipt_launch: manifest parsing and process supervision (no DDS).
add_library(ipt_launch STATIC src/manifest.cpp src/supervisor.cpp src/state_dirs.cpp)
target_include_directories(ipt_launch PUBLIC include)
target_link_libraries(ipt_launch PUBLIC ipt_cli yaml-cpp)

ipt_executable(launch SOURCES apps/launch_main.cpp LIBS ipt_launch)
