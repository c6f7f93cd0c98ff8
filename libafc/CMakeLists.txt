# libafc: the AFC/HRS LTI equivalent, simulators and tuner (issues 4 and 5). Depends on libsysid.
file(GLOB AFC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(AFC_SOURCES)
  add_library(afc STATIC ${AFC_SOURCES})
  target_include_directories(afc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(afc PUBLIC sysid PRIVATE flapkit_warnings)
  flapkit_pch_reuse(afc sysid)
  # FFTW3 for WelchPsd (src/psd.cc).
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
  target_link_libraries(afc PRIVATE PkgConfig::FFTW3)
  # NLopt (its C API) for the tuner (src/tune.cc).
  find_package(NLopt CONFIG REQUIRED)
  target_link_libraries(afc PRIVATE NLopt::nlopt)
endif()

# afc_rt: the dependency-free C99 controller for real-time targets (rt/afc_rt.h).
add_library(afc_rt STATIC ${CMAKE_CURRENT_SOURCE_DIR}/rt/afc_rt.c)
set_target_properties(afc_rt PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(afc_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/rt)
target_compile_options(afc_rt PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${FLAPKIT_WERROR}>:-Werror>)
target_link_libraries(afc_rt PRIVATE m)
