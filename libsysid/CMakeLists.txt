# libsysid: identification, reduction, frequency response, margins. Knows nothing of AFC.
file(GLOB SYSID_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/src/internal/*.cc)
add_library(sysid STATIC ${SYSID_SOURCES})
target_include_directories(sysid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sysid PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE flapkit_warnings)
