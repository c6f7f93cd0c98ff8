cmake_minimum_required(VERSION 3.18)
project(flapkit VERSION 0.1.0 LANGUAGES C CXX)

# flapkit: offline system identification and AFC controller tuning.
# Everything comes from Debian packages (scripts/install_deps.sh); nothing is downloaded here.

option(FLAPKIT_WERROR "Treat compiler warnings as errors" OFF)
set(FLAPKIT_SANITIZERS "" CACHE STRING "Semicolon list of sanitizers, e.g. address;undefined")
option(FLAPKIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLAPKIT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FLAPKIT_CTEST_PER_TEST
       "One ctest entry per test instead of per test suite (tests/CMakeLists.txt)" OFF)
# Off by default: what is built here is also what is installed and packaged (cpack refuses a
# native build), and must run on any x86-64 processor. docs/install.md says what it buys.
option(FLAPKIT_NATIVE "Optimise for this machine's processor (-march=native; local builds only)" OFF)
option(FLAPKIT_PCH "Precompiled headers (Eigen, nlohmann-json, CLI11, GoogleTest): build speed only" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)

# The version is project(VERSION) above and nowhere else: the generated flapkit/version.h
# (flapkit --version, the provenance of every written file), the libraries' SONAME, the CMake
# package, the pkg-config files and the Debian package take it from here.
# The SONAME's version: the major version, and while that is 0 also the minor one (0.x releases
# may change the ABI).
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(FLAPKIT_SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
else()
  set(FLAPKIT_SOVERSION ${PROJECT_VERSION_MAJOR})
endif()
set(FLAPKIT_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
configure_file(cmake/version.h.in ${FLAPKIT_GENERATED_INCLUDE_DIR}/flapkit/version.h @ONLY)

# The libraries' objects are position-independent, so that one compile of each library source
# serves both the static and the shared library (libsysid/CMakeLists.txt). flapkit_pic(TARGET)
# gives TARGET the same flags: -fPIC (also for the programs that share the libraries'
# precompiled header: GCC and Clang refuse a precompiled header made with other -fPIC/-fPIE
# settings), and -fno-semantic-interposition, so that GCC still inlines and calls the library's
# own functions directly, as without -fPIC (Clang does so by default). docs/install.md has the
# measured cost.
function(flapkit_pic target)
  target_compile_options(${target} PRIVATE -fPIC -fno-semantic-interposition)
endfunction()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

# Warnings for our own targets only (third-party headers are included as SYSTEM).
add_library(flapkit_warnings INTERFACE)
target_compile_options(flapkit_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(FLAPKIT_WERROR)
  target_compile_options(flapkit_warnings INTERFACE -Werror)
endif()

# LLVM's linker when the toolchain has it (Debian's lld, scripts/install_deps.sh): it links the
# sanitizer build's test programs in a quarter of GNU ld's time (docs/build.md). The output is
# an ordinary ELF program or library; FLAPKIT_LLD=OFF links with the compiler's default.
option(FLAPKIT_LLD "Link with lld when the compiler accepts -fuse-ld=lld (build speed only)" ON)
if(FLAPKIT_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=lld" FLAPKIT_HAVE_LLD)
  if(FLAPKIT_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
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

# Precompiled headers (docs/build.md). They change how long a build takes, never what it builds:
# every file still includes what it uses. The base set also declares the Eigen instantiations that
# libsysid compiles once (libsysid/pch/eigen_instances.h), so that no file compiles its own
# eigensolver or SVD. flapkit_pch(TARGET [EXTRA HEADERS...]) gives TARGET its own precompiled
# header; flapkit_pch_reuse(TARGET FROM) shares FROM's (the same compiler flags).
# Every header is named by include path, never by absolute path, so that the generated files are
# the same in every checkout and a compiler cache can share them (scripts/test.sh).
set(FLAPKIT_PCH_BASE
  <algorithm> <cmath> <complex> <functional> <iostream> <map> <memory> <sstream> <stdexcept>
  <string> <vector> <Eigen/Dense> <nlohmann/json.hpp> [["eigen_instances.h"]])
target_include_directories(flapkit_warnings INTERFACE ${PROJECT_SOURCE_DIR}/libsysid/pch)
function(flapkit_pch target)
  if(FLAPKIT_PCH)
    target_precompile_headers(${target} PRIVATE ${FLAPKIT_PCH_BASE} ${ARGN})
  endif()
endfunction()
function(flapkit_pch_reuse target from)
  if(FLAPKIT_PCH)
    target_precompile_headers(${target} REUSE_FROM ${from})
  endif()
endfunction()
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # CMake passes Clang's precompiled header as "-Xclang -include -Xclang /absolute/path", which a
  # compiler cache cannot rewrite to a path relative to the checkout, so no other checkout could
  # reuse it (Modules/Compiler/Clang.cmake). The driver's own -include and -include-pch are
  # rewritten. The file is named .clangpch, not .pch, because the driver would load a
  # "HEADER.pch" beside the header by itself, also while making a new one.
  set(CMAKE_PCH_EXTENSION .clangpch)
  set(CMAKE_CXX_COMPILE_OPTIONS_USE_PCH -include-pch <PCH_FILE> -include <PCH_HEADER>)
  set(CMAKE_CXX_COMPILE_OPTIONS_CREATE_PCH -Xclang -emit-pch -include <PCH_HEADER> -x c++-header)
  # Build folders made before this setting hold such a cmake_pch.hxx.pch, which the driver would
  # load while making the new precompiled header.
  file(GLOB_RECURSE _stale_pch "${CMAKE_BINARY_DIR}/*/cmake_pch.hxx.pch")
  if(_stale_pch)
    file(REMOVE ${_stale_pch})
  endif()
endif()
if(FLAPKIT_PCH)
  # A precompiled header that cannot be used is an error (with FLAPKIT_WERROR), not a silent
  # fall-back to the slow path. Clang records the headers' modification times in its precompiled
  # headers and refuses one made in another checkout; -fno-pch-timestamp lets a compiler cache
  # share them (the content is still checked).
  target_compile_options(flapkit_warnings INTERFACE -Winvalid-pch
    "$<$<CXX_COMPILER_ID:Clang>:SHELL:-Xclang -fno-pch-timestamp>")
endif()

# Unity builds (docs/build.md): flapkit_unity(TARGET BATCH SOURCES...) adds SOURCES to TARGET
# as generated files of BATCH sources each, so that the code every file instantiates from the
# same headers (GoogleTest, nlohmann-json, CLI11, Eigen) is compiled once per batch. Each source
# wraps its file-local helpers in a namespace of its own name, so that no helper of one file
# can be seen, or chosen as an overload, by another in its batch. The batches include their
# sources by path from the repository root (CMake's own unity files name them by absolute path,
# which no compiler cache can share between checkouts). FLAPKIT_UNITY=OFF compiles the sources
# one by one.
option(FLAPKIT_UNITY "Compile the test and command files in unity batches (build speed only)" ON)
function(flapkit_unity target batch)
  if(NOT FLAPKIT_UNITY)
    target_sources(${target} PRIVATE ${ARGN})
    return()
  endif()
  list(SORT ARGN)
  set(body "")
  set(count 0)
  set(index 0)
  list(LENGTH ARGN total)
  foreach(src IN LISTS ARGN)
    file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${src})
    string(APPEND body "#include \"${rel}\"\n")
    math(EXPR count "${count} + 1")
    math(EXPR total "${total} - 1")
    if(count EQUAL batch OR total EQUAL 0)
      set(file ${CMAKE_CURRENT_BINARY_DIR}/unity/${target}_${index}.cc)
      file(CONFIGURE OUTPUT ${file} CONTENT
           "// Generated by flapkit_unity (CMakeLists.txt): one unity batch of ${target}.\n${body}"
           @ONLY)
      target_sources(${target} PRIVATE ${file})
      set(body "")
      set(count 0)
      math(EXPR index "${index} + 1")
    endif()
  endforeach()
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
endfunction()

add_subdirectory(libsysid)
add_subdirectory(libafc)
add_subdirectory(apps)
# The Python module (python/, docs/python.md) with Debian's interpreter, not the first python3 on
# PATH (which may be another installation without Debian's numpy). AUTO builds it when pybind11
# is installed; ON requires it.
set(FLAPKIT_PYTHON AUTO CACHE STRING "Build the Python module: AUTO, ON or OFF")
set(FLAPKIT_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
    "The Python interpreter the module is built for and tested with")
# Not in a sanitizer build: Debian's python3 is not instrumented and could not load the module.
if(NOT FLAPKIT_PYTHON STREQUAL "OFF" AND NOT FLAPKIT_SANITIZERS)
  add_subdirectory(python)
endif()

include(cmake/install.cmake)
include(cmake/package.cmake)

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
