include(GoogleTest)
include(${PROJECT_SOURCE_DIR}/cmake/gtest_suites.cmake)
# One test executable per library and one for the program; every test suite (TEST's first
# argument) becomes its own ctest entry (cmake/gtest_suites.cmake; FLAPKIT_CTEST_PER_TEST=ON
# for one entry per TEST). Each executable links only what it tests, so that the build enforces
# the layering:
#   sysid_tests  libsysid (and the shared helpers of util/test_util.cc)
#   afc_tests    libafc, its C99 controller afc_rt, libsysid
#   apps_tests   the flapkit binary (run as a program: util/flapkit_binary.cc), the program's
#                objects (its typed runs, called directly) and libsysid
add_library(flapkit_test_util STATIC ${CMAKE_CURRENT_SOURCE_DIR}/util/test_util.cc)
# Tests may include the libraries' internal headers (src/internal/) to test them directly.
target_include_directories(flapkit_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${PROJECT_SOURCE_DIR}/libsysid/src)
target_link_libraries(flapkit_test_util PUBLIC sysid GTest::gtest PRIVATE flapkit_warnings)
# The test programs' own code at -O1 in the Release build (docs/build.md, "Optimisation
# levels"): what they test is the libraries and the program, compiled at the build's level; a
# test file's work is setting up, a few reference computations and assertions. -O1 compiles in
# two thirds of -O3's time and keeps GCC's flow-based warnings (-Wmaybe-uninitialized).
set(FLAPKIT_TEST_OPT "$<$<CONFIG:Release>:-O1>")
if(FLAPKIT_SANITIZERS)
  # No line tables for the test programs in the sanitizer build, even when the rest of it has
  # them (scripts/test.sh: -g0 by default, FLAPKIT_ASAN_FLAGS="-O1 -g1" for file:line in
  # reports): 15 % of their compile time with Clang. A report still names every function of its
  # stack (from the symbol table).
  list(APPEND FLAPKIT_TEST_OPT -g0)
endif()
target_compile_options(flapkit_test_util PRIVATE ${FLAPKIT_TEST_OPT})
flapkit_pch(flapkit_test_util <gtest/gtest.h>)
# The test programs' main: GoogleTest's, and a suite whose every test skipped itself exits 77 for
# ctest (util/gtest_main.cc). Compiled once.
add_library(flapkit_test_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/util/gtest_main.cc)
target_link_libraries(flapkit_test_main PRIVATE GTest::gtest flapkit_warnings)
target_compile_options(flapkit_test_main PRIVATE ${FLAPKIT_TEST_OPT})
# FlapkitBinary and RunFlapkit (declared in util/test_util.h): linked into apps_tests only, so a
# library test that would run the program does not link.
add_library(flapkit_test_binary STATIC ${CMAKE_CURRENT_SOURCE_DIR}/util/flapkit_binary.cc)
target_link_libraries(flapkit_test_binary PUBLIC flapkit_test_util PRIVATE flapkit_warnings)
target_compile_options(flapkit_test_binary PRIVATE ${FLAPKIT_TEST_OPT})
flapkit_pch_reuse(flapkit_test_binary flapkit_test_util)
# The paths reach only util/test_util.cc (SourcePath) and util/flapkit_binary.cc
# (FlapkitBinary): the test files' compile commands stay the same in every checkout, so a
# compiler cache can share them (docs/build.md).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/util/test_util.cc PROPERTIES
  COMPILE_DEFINITIONS "FLAPKIT_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/util/flapkit_binary.cc PROPERTIES
  COMPILE_DEFINITIONS "FLAPKIT_BINARY=\"$<TARGET_FILE:flapkit>\"")
# In the sanitizer build RunFlapkit runs a plain command line as flapkit::Main in the test process
# (util/flapkit_binary.cc, docs/build.md "Fifth round"); the Release suite starts the program
# for every line.
target_include_directories(flapkit_test_binary PRIVATE ${PROJECT_SOURCE_DIR}/apps)
if(FLAPKIT_SANITIZERS)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/util/flapkit_binary.cc APPEND PROPERTY
               COMPILE_DEFINITIONS FLAPKIT_TEST_IN_PROCESS)
endif()

foreach(dir sysid afc apps)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cc)
  if(_srcs)
    add_executable(${dir}_tests)
    # Unity batches of 8 files (flapkit_unity in CMakeLists.txt, docs/build.md): each test file
    # spends most of its compile time on the same GoogleTest, nlohmann-json and Eigen code.
    flapkit_unity(${dir}_tests 8 ${_srcs})
    target_link_libraries(${dir}_tests PRIVATE flapkit_test_util flapkit_test_main GTest::gtest
                          flapkit_warnings)
    target_compile_options(${dir}_tests PRIVATE ${FLAPKIT_TEST_OPT})
    if(dir STREQUAL "apps")
      # The command-line tests at -O0 in both builds: they run the flapkit program (built at the
      # build's level) or its typed runs (the program's objects) and read what it wrote; their
      # own code does no numerical work worth optimising. -O0 compiles them in a third of -O1's
      # time with Clang and the sanitizers, and in 63 % with GCC (docs/build.md, "Fifth
      # round"); the sanitizers check -O0 code at least as closely, and Clang's flow warnings
      # (-Wsometimes-uninitialized) do not need the optimiser. Other flags than the shared
      # precompiled header's: a precompiled header of their own.
      target_compile_options(${dir}_tests PRIVATE -O0 -g0)
      flapkit_pch(${dir}_tests <gtest/gtest.h>)
    else()
      flapkit_pch_reuse(${dir}_tests flapkit_test_util)
    endif()
    if(dir STREQUAL "afc")
      target_link_libraries(afc_tests PRIVATE afc afc_rt)
      # tests/afc/afc_rt_test.cc compiles a generated C99 header with the project's C compiler.
      target_compile_definitions(afc_tests PRIVATE FLAPKIT_C_COMPILER="${CMAKE_C_COMPILER}")
    endif()
    if(dir STREQUAL "apps")
      # tests/apps/typed_runs_*_test.cc call the commands' typed runs (apps/flapkit/<cmd>.h)
      # directly: the program's objects (not main.cc) are linked in.
      target_link_libraries(apps_tests PRIVATE flapkit_test_binary flapkit_app)
      add_dependencies(apps_tests flapkit)
      # tests/apps/report_cli_test.cc decodes Chromium's screenshot of the report.
      find_package(PkgConfig REQUIRED)
      pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
      target_link_libraries(apps_tests PRIVATE PkgConfig::LIBPNG)
    endif()
    if(FLAPKIT_CTEST_PER_TEST)
      gtest_discover_tests(${dir}_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                           DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
    else()
      # SparseReduce (its 2,000- and 20,000-state strip models): about 60 s alone, 120 s in a
      # cold CI run; started first so that the other suites fill the other core meanwhile.
      flapkit_gtest_suites(${dir}_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TIMEOUT 1800
                           LONG_SUITES SparseReduce)
    endif()
  endif()
endforeach()

# The readers' fuzz targets and their corpora (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

# The installed library as a user's project sees it (tests/install/downstream_test.sh,
# docs/install.md): install into a prefix in the build folder, build and run
# tests/install/downstream against it. Release suite only: it reuses the build it tests, and
# the sanitizer build adds nothing to what it checks.
if(NOT FLAPKIT_SANITIZERS)
  set(_launcher)
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    set(_launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()
  add_test(NAME Install.Downstream
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/downstream_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} ${_launcher})
  set_tests_properties(Install.Downstream PROPERTIES TIMEOUT 600)
  # The Debian package: cpack, dpkg-deb checks, apt-get install, run, remove
  # (tests/install/deb_test.sh). Needs root: skipped (exit 77) otherwise. Not at the same time
  # as Install.Downstream (both install the build's files, and cpack re-runs the install).
  add_test(NAME Install.DebianPackage
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/deb_test.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR})
  set_tests_properties(Install.DebianPackage PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
                       RESOURCE_LOCK flapkit_install)
  set_tests_properties(Install.Downstream PROPERTIES RESOURCE_LOCK flapkit_install)
endif()
