# libsysid: identification, reduction, frequency response, margins. Knows nothing of AFC.
#
# The sources are compiled once, into the object library sysid_objects (position-independent:
# flapkit_pic in CMakeLists.txt), and linked into two libraries (docs/install.md):
#   sysid         static, libflapkit_sysid.a: what the program, the tests and the benchmarks link;
#                 installed as flapkit::sysid_static
#   sysid_shared  shared, libflapkit_sysid.so.<SOVERSION>: installed as flapkit::sysid
file(GLOB SYSID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/src/internal/*.cc)
add_library(sysid_objects OBJECT ${SYSID_SOURCES})
target_include_directories(sysid_objects PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${FLAPKIT_GENERATED_INCLUDE_DIR}
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sysid_objects PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE flapkit_warnings)
flapkit_pch(sysid_objects)
flapkit_pic(sysid_objects)
# The SIMD kernels (src/internal/simd.h) state their operation order, and their SSE2 and AVX2
# variants agree bit for bit: no contraction of a * b + c into an FMA, which GCC and Clang do by
# default wherever FMA is available (-march=native, FLAPKIT_NATIVE).
set_source_files_properties(src/internal/lagged_products.cc src/internal/modal_simulation.cc
                            src/internal/modal_gram.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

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
# Compiled once (sysid_eigen_objects); the static archive sysid_eigen keeps the link order above
# for the static libraries (installed beside libflapkit_sysid.a as libflapkit_sysid_eigen.a,
# flapkit::sysid_eigen); the shared library contains the objects themselves.
file(GLOB SYSID_EIGEN_INSTANCE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/pch/eigen_instances_*.cc)
add_library(sysid_eigen_objects OBJECT ${SYSID_EIGEN_INSTANCE_SOURCES})
target_link_libraries(sysid_eigen_objects PUBLIC Eigen3::Eigen PRIVATE flapkit_warnings)
flapkit_pic(sysid_eigen_objects)
if(FLAPKIT_SANITIZERS)
  # Eigen's own code, like the other third-party numerical code the sanitizer build links,
  # runs uninstrumented (docs/build.md); nor does it need line tables for reports (-g0).
  target_compile_options(sysid_eigen_objects PRIVATE -fno-sanitize=all -g0)
endif()
add_library(sysid_eigen STATIC $<TARGET_OBJECTS:sysid_eigen_objects>)
target_link_libraries(sysid_eigen PUBLIC Eigen3::Eigen)
set_target_properties(sysid_eigen PROPERTIES OUTPUT_NAME flapkit_sysid_eigen LINKER_LANGUAGE CXX)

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
set(FLAPKIT_SUITESPARSE_NAMES umfpack klu btf amd colamd suitesparseconfig)
set(FLAPKIT_SUITESPARSE_NAMES ${FLAPKIT_SUITESPARSE_NAMES} PARENT_SCOPE)  # for flapkit-sysid.pc
foreach(lib ${FLAPKIT_SUITESPARSE_NAMES})
  string(TOUPPER ${lib} _LIB)
  find_library(SUITESPARSE_${_LIB}_LIBRARY ${lib})
  if(NOT SUITESPARSE_${_LIB}_LIBRARY)
    message(FATAL_ERROR "SuiteSparse library lib${lib} not found: install libsuitesparse-dev "
                        "(run scripts/install_deps.sh) or set SUITESPARSE_${_LIB}_LIBRARY")
  endif()
  # The installed static library names them plainly (-lumfpack ...), not by this build's paths.
  list(APPEND FLAPKIT_SUITESPARSE_LIBRARIES
       $<BUILD_INTERFACE:${SUITESPARSE_${_LIB}_LIBRARY}> $<INSTALL_INTERFACE:${lib}>)
endforeach()
target_include_directories(sysid_objects SYSTEM PRIVATE ${SUITESPARSE_INCLUDE_DIR})

# matio for MATLAB/Octave MAT files (sysid/mat_file.h; Debian libmatio-dev, built with HDF5 for
# v7.3 files): only in the module libflapkit_mat.so (module/mat_module.cc), which mat_file.cc
# loads on the first MAT file (src/internal/module_loader.h), so that neither the program nor
# the libraries load matio, HDF5 and curl otherwise (issue 15, item 8; docs/identification.md,
# "Start-up"). Built beside the program (build/bin/), installed in lib/<arch>/flapkit/.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
add_library(flapkit_mat MODULE ${CMAKE_CURRENT_SOURCE_DIR}/module/mat_module.cc)
target_include_directories(flapkit_mat PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${FLAPKIT_GENERATED_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(flapkit_mat PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json
                      PkgConfig::MATIO flapkit_warnings)
# Only the entry point flapkit_mat_module_v1 is exported.
set_target_properties(flapkit_mat PROPERTIES OUTPUT_NAME flapkit_mat
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# Where the installed program finds the modules (module_loader.cc): from bin/ to lib/<arch>/flapkit.
file(RELATIVE_PATH FLAPKIT_MODULES_FROM_BINDIR /p/${CMAKE_INSTALL_BINDIR}
     /p/${CMAKE_INSTALL_LIBDIR}/flapkit)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/internal/module_loader.cc PROPERTIES
  COMPILE_DEFINITIONS "FLAPKIT_MODULES_FROM_BINDIR=\"${FLAPKIT_MODULES_FROM_BINDIR}\"")
target_link_libraries(sysid_objects PRIVATE ${CMAKE_DL_LIBS})

add_library(sysid STATIC $<TARGET_OBJECTS:sysid_objects>)
add_library(sysid_shared SHARED $<TARGET_OBJECTS:sysid_objects> $<TARGET_OBJECTS:sysid_eigen_objects>)
target_link_libraries(sysid PRIVATE sysid_eigen)
foreach(t sysid sysid_shared)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${FLAPKIT_GENERATED_INCLUDE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${t} PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                        PRIVATE ${FLAPKIT_SUITESPARSE_LIBRARIES} ${CMAKE_DL_LIBS})
  # Whatever links libsysid gets the MAT-file module beside it in the build.
  add_dependencies(${t} flapkit_mat)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME flapkit_sysid LINKER_LANGUAGE CXX)
endforeach()
set_target_properties(sysid PROPERTIES EXPORT_NAME sysid_static)
set_target_properties(sysid_shared PROPERTIES EXPORT_NAME sysid VERSION ${PROJECT_VERSION}
                      SOVERSION ${FLAPKIT_SOVERSION})
