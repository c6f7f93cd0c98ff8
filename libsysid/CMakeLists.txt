# libsysid: identification, reduction, frequency response, margins. Knows nothing of AFC.
file(GLOB SYSID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/src/internal/*.cc)
add_library(sysid STATIC ${SYSID_SOURCES})
target_include_directories(sysid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sysid PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE flapkit_warnings)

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
