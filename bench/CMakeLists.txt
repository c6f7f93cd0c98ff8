# Google Benchmark programs; bench/run.sh builds and runs them and the scaling study.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sysid benchmark::benchmark flapkit_warnings)
  target_compile_definitions(${name} PRIVATE FLAPKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# Studies: plain programs that print tables (bench/run.sh runs them).
file(GLOB STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_study.cc)
foreach(src ${STUDY_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sysid flapkit_warnings)
  target_compile_definitions(${name} PRIVATE FLAPKIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
