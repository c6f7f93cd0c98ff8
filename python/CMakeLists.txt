# The Python module (docs/python.md): flapkit/ (this folder's package) with the bindings
# flapkit/_flapkit.*.so (flapkit_module.cc, pybind11), built into build/python/flapkit/, so that
# PYTHONPATH=build/python imports it from the build (tests/python). Debian's interpreter and
# packages: python3-pybind11, python3-numpy (scripts/install_deps.sh test).
# The module links the static libraries (position-independent), so it loads without
# libflapkit_*.so beside it.
set(Python_EXECUTABLE ${FLAPKIT_PYTHON_EXECUTABLE})
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  if(FLAPKIT_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "pybind11 not found: install python3-pybind11 and python3-dev "
                        "(scripts/install_deps.sh test), or configure with -DFLAPKIT_PYTHON=OFF")
  endif()
  message(STATUS "pybind11 not found: the Python module (python/) is not built")
  return()
endif()
set(FLAPKIT_PYTHON_BUILT ON PARENT_SCOPE)
set(FLAPKIT_PYTHON_INTERPRETER ${Python_EXECUTABLE} PARENT_SCOPE)

# NO_EXTRAS: no link-time optimisation (the link would compile the libraries again) and no
# stripping here (cpack strips what it packages).
pybind11_add_module(_flapkit NO_EXTRAS flapkit_module.cc)
target_link_libraries(_flapkit PRIVATE afc flapkit_warnings)
set_target_properties(_flapkit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/flapkit)
# The bindings only convert arguments; the work is in the libraries. -O1: 12.8 CPU s to
# compile, against 17.7 s at -O3 (docs/install.md).
target_compile_options(_flapkit PRIVATE $<$<CONFIG:Release>:-O1>)
file(GLOB FLAPKIT_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flapkit/*.py)
foreach(py ${FLAPKIT_PY_SOURCES})
  get_filename_component(name ${py} NAME)
  configure_file(${py} ${PROJECT_BINARY_DIR}/python/flapkit/${name} COPYONLY)
endforeach()

# Installed into Debian's dist-packages of the interpreter's version
# (lib/python3/dist-packages: where Debian's python3 looks under /usr and /usr/local).
set(FLAPKIT_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where the Python package flapkit is installed, relative to the prefix")
install(TARGETS _flapkit LIBRARY DESTINATION ${FLAPKIT_PYTHON_INSTALL_DIR}/flapkit COMPONENT flapkit)
install(FILES ${FLAPKIT_PY_SOURCES} DESTINATION ${FLAPKIT_PYTHON_INSTALL_DIR}/flapkit COMPONENT flapkit)
