# The one binary, build/bin/flapkit: main.cc plus one file per subcommand.
file(GLOB FLAPKIT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flapkit/*.cc)
list(FILTER FLAPKIT_APP_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
# OBJECT library: every command file is linked in, so each can register itself (common.h).
add_library(flapkit_app OBJECT ${FLAPKIT_APP_SOURCES})
target_include_directories(flapkit_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flapkit_app PUBLIC sysid CLI11::CLI11 PRIVATE flapkit_warnings)
# Plots (apps/flapkit/plot.h): PLplot's C library with its SVG and Cairo (PNG) drivers
# (Debian: libplplot-dev, plplot-driver-cairo; scripts/install_deps.sh).
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
target_link_libraries(flapkit_app PRIVATE PkgConfig::PLPLOT)
if(TARGET afc)
  target_link_libraries(flapkit_app PUBLIC afc)
endif()
add_executable(flapkit flapkit/main.cc)
target_link_libraries(flapkit PRIVATE flapkit_app flapkit_warnings)
