# A user's project built against an installed flapkit (tests/install/downstream_test.sh,
# docs/install.md): find_package(flapkit) and its namespaced targets, nothing else.
cmake_minimum_required(VERSION 3.18)
project(flapkit_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(flapkit 0.1 REQUIRED)

# main.cc compiled once, linked twice: against the shared and the static libraries.
add_library(downstream_main OBJECT main.cc)
target_link_libraries(downstream_main PRIVATE flapkit::afc)
add_executable(downstream $<TARGET_OBJECTS:downstream_main>)
target_link_libraries(downstream PRIVATE flapkit::afc)
add_executable(downstream_static $<TARGET_OBJECTS:downstream_main>)
target_link_libraries(downstream_static PRIVATE flapkit::afc_static)
