# One ctest entry per GoogleTest suite (docs/build.md, "One process per suite").
#
#   flapkit_gtest_suites(<target> WORKING_DIRECTORY <dir> TIMEOUT <s>)
#
# Like GoogleTest's gtest_discover_tests (POST_BUILD mode), but each entry runs a whole suite,
# `<target> --gtest_filter=<Suite>.*`, named `<Suite>`: every test of the suite runs, in one
# process instead of one process per test. Under the sanitizers a process costs 80-170 ms to
# start and to leave (LeakSanitizer scans the runtime's 10 MB of zeroed tables at exit), which
# was a sixth of the sanitizer suite. A suite whose every test skipped itself exits 77
# (tests/util/gtest_main.cc) and shows as skipped; a failing test fails its suite, and the
# output names it. Suites are scheduled longest first by COST (their number of tests; the
# suites named in LONG_SUITES first of all).
# FLAPKIT_CTEST_PER_TEST=ON restores one entry per test (gtest_discover_tests).
set(_FLAPKIT_GTEST_SUITES_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/gtest_suites_list.cmake")

function(flapkit_gtest_suites target)
  cmake_parse_arguments(ARG "" "WORKING_DIRECTORY;TIMEOUT" "LONG_SUITES" ${ARGN})
  string(REPLACE ";" "," long_suites "${ARG_LONG_SUITES}")
  set(tests_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_suites.cmake")
  set(include_file "${CMAKE_CURRENT_BINARY_DIR}/${target}_suites_include.cmake")
  add_custom_command(
    TARGET ${target} POST_BUILD
    BYPRODUCTS "${tests_file}"
    COMMAND "${CMAKE_COMMAND}" "-DTEST_EXECUTABLE=$<TARGET_FILE:${target}>"
            "-DCTEST_FILE=${tests_file}" "-DWORKING_DIR=${ARG_WORKING_DIRECTORY}"
            "-DTIMEOUT=${ARG_TIMEOUT}" "-DLONG_SUITES=${long_suites}"
            -P "${_FLAPKIT_GTEST_SUITES_SCRIPT}"
    VERBATIM)
  file(WRITE "${include_file}"
       "if(EXISTS \"${tests_file}\")\n"
       "  include(\"${tests_file}\")\n"
       "else()\n"
       "  add_test(${target}_NOT_BUILT ${target}_NOT_BUILT)\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${include_file}")
endfunction()
