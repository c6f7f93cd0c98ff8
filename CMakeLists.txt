cmake_minimum_required(VERSION 3.18)
project(flapkit VERSION 0.1.0 LANGUAGES C CXX)

# flapkit: offline system identification and AFC controller tuning.
# Everything comes from Debian packages (scripts/install_deps.sh); nothing is downloaded here.

option(FLAPKIT_WERROR "Treat compiler warnings as errors" OFF)
set(FLAPKIT_SANITIZERS "" CACHE STRING "Semicolon list of sanitizers, e.g. address;undefined")
option(FLAPKIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLAPKIT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FLAPKIT_NATIVE "Optimise for this machine's processor (-march=native)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

# Warnings for our own targets only (third-party headers are included as SYSTEM).
add_library(flapkit_warnings INTERFACE)
target_compile_options(flapkit_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(FLAPKIT_WERROR)
  target_compile_options(flapkit_warnings INTERFACE -Werror)
endif()

if(FLAPKIT_NATIVE)
  # AVX-512 is left out: GCC 12 warns falsely (-Wmaybe-uninitialized) inside Eigen's AVX-512
  # kernels, and the 256-bit AVX2/FMA code is as fast for these matrix sizes.
  add_compile_options(-march=native -mno-avx512f)
endif()

if(FLAPKIT_SANITIZERS)
  string(REPLACE ";" "," _san "${FLAPKIT_SANITIZERS}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_san})
endif()

add_subdirectory(libsysid)
add_subdirectory(libafc)
add_subdirectory(apps)

if(FLAPKIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(FLAPKIT_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ not built")
  endif()
endif()
