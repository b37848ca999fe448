cmake_minimum_required(VERSION 3.22)
project(ipt_align VERSION 0.1.0 LANGUAGES CXX)

# One place for the build conventions of every component.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_compile_options(-Wall -Wextra)

option(IPT_BUILD_TESTS "Build the tests" ON)
# tests/sanitize.sh builds a second tree with this on and runs the unit, loop and component tiers.
option(IPT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(IPT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)

# Version string shared by every executable's --version.
set(IPT_VERSION ${PROJECT_VERSION})

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(IptIdl)
include(IptComponent)

add_subdirectory(idl)

# Components, in dependency order. Each folder owns its own CMakeLists.txt (a missing one is an
# error, never a component silently left out).
foreach(dir
    components/common
    components/physics
    components/estimator
    components/sensor
    components/actuator
    components/mission
    components/fleet
    components/launch)
  add_subdirectory(${dir})
endforeach()

if(IPT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
