# Google Benchmark programs; bench/run.sh builds and runs them and the scaling study.
# bench_paths.cc alone knows the checkout's path (SourcePath): the benchmark files' compile
# commands stay the same in every checkout, so a compiler cache can share them (docs/build.md).
add_library(flapkit_bench_util STATIC bench_paths.cc bench_plants.cc)
target_link_libraries(flapkit_bench_util PUBLIC sysid PRIVATE flapkit_warnings)
# tests/util/plants.h and tests/util/flight_options.h: the reference systems and fixtures that a
# benchmark shares with the tests, header only (no GoogleTest, no tests/util library).
target_include_directories(flapkit_bench_util PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(flapkit_bench_util PRIVATE FLAPKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
flapkit_pch_reuse(flapkit_bench_util sysid_objects)
flapkit_pic(flapkit_bench_util)
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE flapkit_bench_util benchmark::benchmark afc flapkit_warnings)
  flapkit_pch_reuse(${name} sysid_objects)
  flapkit_pic(${name})
endforeach()

# Studies: plain programs that print tables (bench/run.sh runs them).
file(GLOB STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_study.cc)
foreach(src ${STUDY_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE flapkit_bench_util flapkit_warnings)
  flapkit_pch_reuse(${name} sysid_objects)
  flapkit_pic(${name})
endforeach()
