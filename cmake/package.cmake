# The Debian package (docs/install.md): `cpack` in the build folder writes
# flapkit_<version>_amd64.deb with everything `cmake --install` installs under /usr: the
# program, the shared and static libraries, the headers, the CMake and pkg-config files, the
# C99 controller sources, the Python module and the docs. Its run-time dependencies are found
# by dpkg-shlibdeps from the binaries; the headers' (Eigen, nlohmann-json) and the Python
# module's (python3 of the version it was built for, numpy) are declared here.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME flapkit)
set(CPACK_PACKAGE_VENDOR "flapkit")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "offline system identification and AFC controller tuning (program, C++ library, Python module)")
set(CPACK_PACKAGE_DESCRIPTION
    "flapkit identifies discrete-time models from input/output records (subspace and ARX), reduces and analyses them (Bode, stability margins), and analyses, simulates and tunes adaptive feedforward cancellation controllers. This package holds the flapkit program, the libraries libflapkit_sysid and libflapkit_afc (shared and static) with their headers, CMake package and pkg-config files, the C99 real-time controller sources, the Python module flapkit and the documentation.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # flapkit_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "flapkit developers <flapkit@localhost>")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
# gzip: an xz package took most of the packaging time for no use here.
set(CPACK_DEBIAN_COMPRESSION_TYPE gzip)
set(CPACK_STRIP_FILES ON)
set(_deps "libeigen3-dev (>= 3.3), nlohmann-json3-dev (>= 3.10)")
if(FLAPKIT_PYTHON_BUILT)
  execute_process(COMMAND ${FLAPKIT_PYTHON_INTERPRETER} -c
                  "import sys; print('%d.%d %d.%d' % (sys.version_info[0], sys.version_info[1], sys.version_info[0], sys.version_info[1] + 1))"
                  OUTPUT_VARIABLE _pyver OUTPUT_STRIP_TRAILING_WHITESPACE)
  separate_arguments(_pyver)
  list(GET _pyver 0 _py_this)
  list(GET _pyver 1 _py_next)
  string(APPEND _deps ", python3 (>= ${_py_this}~), python3 (<< ${_py_next}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${_deps}")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-scipy")
# Packaged binaries must run on any x86-64 processor: cpack refuses a -march=native build (and a
# sanitizer build).
set(FLAPKIT_CPACK_NATIVE ${FLAPKIT_NATIVE})
set(FLAPKIT_CPACK_SANITIZERS "${FLAPKIT_SANITIZERS}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/cpack_project_config.cmake.in
               ${PROJECT_BINARY_DIR}/cmake/cpack_project_config.cmake @ONLY)
set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/cmake/cpack_project_config.cmake)
include(CPack)
