# Fuzz targets of the input readers (docs/reliability.md, "Fuzzing"): one LLVMFuzzerTestOneInput
# per reader in NAME_fuzz.cc, each with its seed corpus in corpus/NAME/ (the issue-16
# reproducers, minimised, among them).
#  - Any build but the Clang sanitizer one: NAME_replay, the target linked with replay_main.cc
#    (no libFuzzer), and the ctest test fuzz_replay_NAME that runs every seed once.
#  - The Clang sanitizer build (scripts/test.sh, FLAPKIT_SANITIZERS): fuzz_NAME, linked with
#    libFuzzer (-fsanitize=fuzzer on top of the build's address,undefined), the ctest test
#    fuzz_replay_NAME that runs every seed once, whole (libFuzzer given files runs each), and
#    fuzz_NAME that runs the seeds (cut to -max_len) and then FLAPKIT_FUZZ_RUNS mutated inputs
#    from a fixed seed (a fixed number of runs, not a time: the same work on every machine).
set(FLAPKIT_FUZZ_TARGETS csv lift_csv model_json afc_config matrix_market)
set(FLAPKIT_FUZZ_RUNS 4000 CACHE STRING "libFuzzer runs per fuzz target in ctest (the sanitizer build)")

# FLAPKIT_FUZZ_COVERAGE: the readers compiled once more with libFuzzer's coverage
# instrumentation, so that its mutations are guided by what they reach. Off in CI (the copy costs
# about 100 CPU s of the sanitizer build; CI's fixed runs are then guided by the targets' own
# code only); on for a fuzzing campaign (docs/reliability.md, "Fuzzing").
option(FLAPKIT_FUZZ_COVERAGE "Fuzz targets: the readers with libFuzzer's coverage instrumentation" OFF)

if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND FLAPKIT_SANITIZERS)
  set(_fuzz_readers)
  if(FLAPKIT_FUZZ_COVERAGE)
    # The readers once more, with libFuzzer's coverage instrumentation (which guides its mutations);
    # the rest of the libraries is linked as built. Each file here defines every symbol its copy in
    # libsysid/libafc defines, so the archive's copy is never linked in as well.
    add_library(flapkit_fuzz_readers OBJECT
      ${PROJECT_SOURCE_DIR}/libsysid/src/text.cc
      ${PROJECT_SOURCE_DIR}/libsysid/src/file_io.cc
      ${PROJECT_SOURCE_DIR}/libsysid/src/csv.cc
      ${PROJECT_SOURCE_DIR}/libsysid/src/state_space.cc
      ${PROJECT_SOURCE_DIR}/libsysid/src/matrix_market.cc
      ${PROJECT_SOURCE_DIR}/libafc/src/config.cc
      ${PROJECT_SOURCE_DIR}/libafc/src/lift.cc)
    # No precompiled header here (its flags differ), but its declarations of the Eigen
    # decompositions compiled once in sysid_eigen: without them state_space.cc instantiates and
    # instruments them itself (54 s of CPU time with Clang -O1 and the sanitizers, 18 s with them).
    target_compile_options(flapkit_fuzz_readers PRIVATE -fsanitize=fuzzer-no-link
                           "SHELL:-include eigen_instances.h")
    target_include_directories(flapkit_fuzz_readers PRIVATE ${PROJECT_SOURCE_DIR}/libsysid/src)
    target_link_libraries(flapkit_fuzz_readers PUBLIC sysid afc PRIVATE flapkit_warnings)
    set(_fuzz_readers $<TARGET_OBJECTS:flapkit_fuzz_readers>)
  endif()
  foreach(t ${FLAPKIT_FUZZ_TARGETS})
    add_executable(fuzz_${t} ${t}_fuzz.cc ${_fuzz_readers})
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${t} PRIVATE sysid afc flapkit_warnings)
    # New inputs go to a folder of the build, never into the source tree's corpus.
    set(_new ${CMAKE_CURRENT_BINARY_DIR}/new_corpus/${t})
    file(MAKE_DIRECTORY ${_new})
    add_test(NAME fuzz_${t}
             COMMAND fuzz_${t} -runs=${FLAPKIT_FUZZ_RUNS} -seed=1 -max_len=4096 -rss_limit_mb=1024
                     -print_final_stats=1 ${_new} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz_${t} PROPERTIES TIMEOUT 300)
    file(GLOB _seeds CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}/*)
    add_test(NAME fuzz_replay_${t} COMMAND fuzz_${t} ${_seeds})
  endforeach()
else()
  foreach(t ${FLAPKIT_FUZZ_TARGETS})
    add_executable(fuzz_${t}_replay ${t}_fuzz.cc replay_main.cc)
    target_link_libraries(fuzz_${t}_replay PRIVATE sysid afc flapkit_warnings)
    add_test(NAME fuzz_replay_${t}
             COMMAND fuzz_${t}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  endforeach()
endif()
