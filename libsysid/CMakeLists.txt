# libsysid: identification, reduction, frequency response, margins. Knows nothing of AFC.
file(GLOB SYSID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/src/internal/*.cc)
add_library(sysid STATIC ${SYSID_SOURCES})
target_include_directories(sysid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sysid PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE flapkit_warnings sysid_eigen)
flapkit_pch(sysid)

# sysid_eigen: Eigen's decompositions (eigensolvers, Schur, SVD, LU, QR), compiled once for the
# project (docs/build.md). Linked after every other library, so that where one of its inline
# Eigen helpers is also compiled elsewhere, the other copy is the one a program uses.
# In the sanitizer build this third-party code is compiled without the sanitizers, like the
# system libraries the project links (SuiteSparse, NLopt, FFTW): ASan makes Eigen's Francis QR
# steps 10x slower (every small block object it copies becomes a checked memcpy; `tune` of the
# sample model took 30.6 s instead of 2.8 s), which was most of the sanitizer suite's time.
# Eigen's own assertions stay on there, and every file of flapkit that calls these functions
# stays instrumented.
# pch/eigen_instances_*.cc define what pch/eigen_instances.h declares to every other file.
file(GLOB SYSID_EIGEN_INSTANCE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/pch/eigen_instances_*.cc)
add_library(sysid_eigen STATIC ${SYSID_EIGEN_INSTANCE_SOURCES})
target_link_libraries(sysid_eigen PUBLIC Eigen3::Eigen PRIVATE flapkit_warnings)
if(FLAPKIT_SANITIZERS)
  target_compile_options(sysid_eigen PRIVATE -fno-sanitize=all)
endif()

# SuiteSparse (UMFPACK, KLU and their orderings) for the sparse descriptor models of sparse_model.h. Debian
# 12 ships SuiteSparse 5.12 without CMake config files, so find the header and libraries
# directly (package libsuitesparse-dev, installed by scripts/install_deps.sh).
find_path(SUITESPARSE_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse)
if(NOT SUITESPARSE_INCLUDE_DIR)
  message(FATAL_ERROR "SuiteSparse headers (suitesparse/klu.h) not found: install "
                      "libsuitesparse-dev (run scripts/install_deps.sh) or set "
                      "SUITESPARSE_INCLUDE_DIR")
endif()
set(FLAPKIT_SUITESPARSE_LIBRARIES)
foreach(lib umfpack klu btf amd colamd suitesparseconfig)
  string(TOUPPER ${lib} _LIB)
  find_library(SUITESPARSE_${_LIB}_LIBRARY ${lib})
  if(NOT SUITESPARSE_${_LIB}_LIBRARY)
    message(FATAL_ERROR "SuiteSparse library lib${lib} not found: install libsuitesparse-dev "
                        "(run scripts/install_deps.sh) or set SUITESPARSE_${_LIB}_LIBRARY")
  endif()
  list(APPEND FLAPKIT_SUITESPARSE_LIBRARIES ${SUITESPARSE_${_LIB}_LIBRARY})
endforeach()
target_include_directories(sysid SYSTEM PRIVATE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(sysid PRIVATE ${FLAPKIT_SUITESPARSE_LIBRARIES})
