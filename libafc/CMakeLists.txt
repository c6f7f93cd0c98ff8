# libafc: the AFC/HRS LTI equivalent, simulators and tuner (issues 4 and 5). Depends on libsysid.
file(GLOB AFC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
if(AFC_SOURCES)
  add_library(afc STATIC ${AFC_SOURCES})
  target_include_directories(afc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(afc PUBLIC sysid PRIVATE flapkit_warnings)
  # FFTW3 for WelchPsd (src/psd.cc).
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
  target_link_libraries(afc PRIVATE PkgConfig::FFTW3)
endif()
