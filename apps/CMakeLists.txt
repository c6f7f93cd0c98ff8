# The one binary, build/bin/flapkit: main.cc plus one file per subcommand.
file(GLOB FLAPKIT_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flapkit/*.cc)
list(FILTER FLAPKIT_APP_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
# Every file of the program but main.cc (the commands, their typed runs (*_run.cc, README "A
# command in three parts") and the shared files) is compiled in unity batches of 8
# (flapkit_unity in CMakeLists.txt, docs/build.md): each spends most of its compile time on the
# same CLI11, nlohmann-json and Eigen code. Each file keeps its helpers in a namespace named
# after it (namespace <file_stem> { namespace { ... } }), so that files of one batch never clash.
# OBJECT library: every command file is linked in, so each can register itself (common.h).
add_library(flapkit_app OBJECT)
flapkit_unity(flapkit_app 8 ${FLAPKIT_APP_SOURCES})
target_include_directories(flapkit_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           # libsysid's header-only number formatting (internal/number_format.h)
                           PRIVATE ${PROJECT_SOURCE_DIR}/libsysid/src)
target_link_libraries(flapkit_app PUBLIC sysid afc CLI11::CLI11 PRIVATE flapkit_warnings)
flapkit_pch(flapkit_app <CLI/CLI.hpp>)
# The program's own code at -O2 in the Release build (docs/build.md, "Optimisation levels"):
# flags, files, JSON, tables and plots, and the calls into the libraries, whose numerical code
# keeps the build's -O3. -O2 is the level Debian builds its packages with; -O3 cost this code a
# third more compile time for nothing a user would measure.
target_compile_options(flapkit_app PRIVATE $<$<CONFIG:Release>:-O2>)
# Plots (apps/flapkit/plot.h): PLplot's C library with its SVG and Cairo (PNG) drivers
# (Debian: libplplot-dev, plplot-driver-cairo; scripts/install_deps.sh), only in the module
# libflapkit_plot.so (flapkit/modules/plot_module.cc), which plot.cc loads on the first plot
# (libsysid/src/internal/module_loader.h): the program itself does not load PLplot, Cairo, Pango
# and fontconfig (issue 15, item 8). Built beside the program, installed in lib/<arch>/flapkit/.
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
add_library(flapkit_plot MODULE flapkit/modules/plot_module.cc flapkit/modules/plot_panel.cc)
target_include_directories(flapkit_plot PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flapkit_plot PRIVATE PkgConfig::PLPLOT flapkit_warnings)
target_compile_options(flapkit_plot PRIVATE $<$<CONFIG:Release>:-O2>)
set_target_properties(flapkit_plot PROPERTIES OUTPUT_NAME flapkit_plot
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_executable(flapkit flapkit/main.cc)
target_link_libraries(flapkit PRIVATE flapkit_app flapkit_warnings)
add_dependencies(flapkit flapkit_plot)
