# What `cmake --install` installs (docs/install.md), and the Debian package (cpack, below):
#   bin/flapkit
#   lib/libflapkit_sysid.so.X.Y.Z, libflapkit_afc.so.X.Y.Z (SONAME libflapkit_*.so.SOVERSION)
#   lib/libflapkit_sysid.a, libflapkit_sysid_eigen.a, libflapkit_afc.a
#   lib/flapkit/libflapkit_mat.so, libflapkit_plot.so: MAT files and plots, loaded on first use
#   include/sysid/*.h, include/afc/*.h, include/flapkit/version.h
#   lib/cmake/flapkit/: find_package(flapkit) with flapkit::sysid, flapkit::afc (shared) and
#                       flapkit::sysid_static, flapkit::afc_static
#   lib/pkgconfig/flapkit-sysid.pc, flapkit-afc.pc
#   share/flapkit/rt/afc_rt.c, afc_rt.h: the C99 real-time controller, as sources
#   share/doc/flapkit/: README.md and docs/
include(CMakePackageConfigHelpers)

set(FLAPKIT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/flapkit)

install(TARGETS flapkit RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT flapkit)
# The modules loaded on first use (libsysid/src/internal/module_loader.h): MAT files and plots.
install(TARGETS flapkit_mat flapkit_plot LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/flapkit
        COMPONENT flapkit)
install(TARGETS sysid_shared afc_shared sysid afc sysid_eigen EXPORT flapkitTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        COMPONENT flapkit)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/libsysid/include/sysid ${PROJECT_SOURCE_DIR}/libafc/include/afc
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT flapkit FILES_MATCHING PATTERN "*.h")
install(FILES ${FLAPKIT_GENERATED_INCLUDE_DIR}/flapkit/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/flapkit COMPONENT flapkit)
install(FILES ${PROJECT_SOURCE_DIR}/libafc/rt/afc_rt.c ${PROJECT_SOURCE_DIR}/libafc/rt/afc_rt.h
        DESTINATION ${CMAKE_INSTALL_DATADIR}/flapkit/rt COMPONENT flapkit)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT flapkit)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs
        COMPONENT flapkit)

install(EXPORT flapkitTargets NAMESPACE flapkit:: DESTINATION ${FLAPKIT_CMAKE_DIR}
        COMPONENT flapkit)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/flapkitConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/flapkitConfig.cmake INSTALL_DESTINATION ${FLAPKIT_CMAKE_DIR})
# 0.x: a newer minor version may change the API, so only the same minor version is compatible.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(_compat SameMinorVersion)
else()
  set(_compat SameMajorVersion)
endif()
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/flapkitConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY ${_compat})
install(FILES ${PROJECT_BINARY_DIR}/cmake/flapkitConfig.cmake
        ${PROJECT_BINARY_DIR}/cmake/flapkitConfigVersion.cmake
        DESTINATION ${FLAPKIT_CMAKE_DIR} COMPONENT flapkit)

# pkg-config: relocatable (prefix found from the .pc file's own folder).
file(RELATIVE_PATH FLAPKIT_PC_PREFIX_FROM_PCFILEDIR /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
string(REGEX REPLACE "/$" "" FLAPKIT_PC_PREFIX_FROM_PCFILEDIR "${FLAPKIT_PC_PREFIX_FROM_PCFILEDIR}")
string(REPLACE ";" " -l" FLAPKIT_PC_SUITESPARSE "-l${FLAPKIT_SUITESPARSE_NAMES}")
foreach(pc sysid afc)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/flapkit-${pc}.pc.in
                 ${PROJECT_BINARY_DIR}/pkgconfig/flapkit-${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/pkgconfig/flapkit-${pc}.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT flapkit)
endforeach()
