# libafc: the AFC/HRS LTI equivalent, simulators and tuner (issues 4 and 5). Depends on libsysid.
# Compiled once (afc_objects, position-independent) and linked into the static library afc
# (libflapkit_afc.a, installed as flapkit::afc_static) and the shared library afc_shared
# (libflapkit_afc.so.<SOVERSION>, flapkit::afc), like libsysid.
file(GLOB AFC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(afc_objects OBJECT ${AFC_SOURCES})
target_include_directories(afc_objects PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           # libsysid's header-only internal helpers (internal/number_format.h)
                           PRIVATE ${PROJECT_SOURCE_DIR}/libsysid/src)
target_link_libraries(afc_objects PUBLIC sysid_objects PRIVATE flapkit_warnings)
flapkit_pch_reuse(afc_objects sysid_objects)
flapkit_pic(afc_objects)
# FFTW3 for WelchPsd (src/psd.cc).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# NLopt (its C API) for the tuner (src/tune.cc).
find_package(NLopt CONFIG REQUIRED)
target_link_libraries(afc_objects PRIVATE PkgConfig::FFTW3 NLopt::nlopt)

add_library(afc STATIC $<TARGET_OBJECTS:afc_objects>)
add_library(afc_shared SHARED $<TARGET_OBJECTS:afc_objects>)
target_link_libraries(afc PUBLIC sysid)
target_link_libraries(afc_shared PUBLIC sysid_shared)
foreach(t afc afc_shared)
  target_include_directories(${t} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # The installed static library names them plainly (-lfftw3 -lnlopt), not by imported targets
  # that a user's project would have to define.
  target_link_libraries(${t} PRIVATE $<BUILD_INTERFACE:PkgConfig::FFTW3>
                        $<BUILD_INTERFACE:NLopt::nlopt> $<INSTALL_INTERFACE:fftw3>
                        $<INSTALL_INTERFACE:nlopt>)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME flapkit_afc LINKER_LANGUAGE CXX)
endforeach()
set_target_properties(afc PROPERTIES EXPORT_NAME afc_static)
set_target_properties(afc_shared PROPERTIES EXPORT_NAME afc VERSION ${PROJECT_VERSION}
                      SOVERSION ${FLAPKIT_SOVERSION})

# afc_rt: the dependency-free C99 controller for real-time targets (rt/afc_rt.h). Installed as
# sources (share/flapkit/rt), to be compiled into the target's firmware.
add_library(afc_rt STATIC ${CMAKE_CURRENT_SOURCE_DIR}/rt/afc_rt.c)
set_target_properties(afc_rt PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(afc_rt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/rt)
target_compile_options(afc_rt PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${FLAPKIT_WERROR}>:-Werror>)
target_link_libraries(afc_rt PRIVATE m)
