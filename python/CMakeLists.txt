# The snapmc Python package: the compiled core `_snapmc` (pybind11; wiring only, like cli/) and the
# pure-Python modules of snapmc/, assembled in ${CMAKE_CURRENT_BINARY_DIR} (build/python), so
# `PYTHONPATH=build/python python3 -c "import snapmc"` works from the build tree. `cmake --install`
# puts the package where the interpreter looks (lib/pythonX.Y/dist-packages under the prefix on
# Debian) and the ParaView plugin in share/snapmc/paraview.

# The interpreter: the one given (-DPython3_EXECUTABLE=...), else the first python3 on PATH that
# imports NumPy. (A pyenv or virtualenv python3 without NumPy ahead of /usr/bin on PATH would
# otherwise give a module no test can import.)
function(snapmc_python_has_numpy result candidate)
  execute_process(COMMAND "${candidate}" -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
if(NOT Python3_EXECUTABLE)
  find_program(SNAPMC_PYTHON3 NAMES python3 VALIDATOR snapmc_python_has_numpy
               DOC "python3 with NumPy for the snapmc Python package")
  if(SNAPMC_PYTHON3)
    set(Python3_EXECUTABLE "${SNAPMC_PYTHON3}")
  endif()
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "snapmc Python package: skipped (needs python3 with NumPy, its headers and pybind11: "
                 "apt-get install python3-dev python3-numpy pybind11-dev; -DSNAPMC_BUILD_PYTHON=OFF silences this)")
  unset(SNAPMC_PYTHON_EXECUTABLE CACHE)
  return()
endif()
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy" RESULT_VARIABLE _numpy_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _numpy_rc EQUAL 0)
  message(STATUS "snapmc Python package: skipped (${Python3_EXECUTABLE} cannot import numpy: apt-get install python3-numpy)")
  unset(SNAPMC_PYTHON_EXECUTABLE CACHE)
  return()
endif()
message(STATUS "snapmc Python package: ${Python3_EXECUTABLE} (Python ${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/snapmc)
file(GLOB _core_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no LTO or strip for a module that only wires the libraries (keeps builds short).
pybind11_add_module(snapmc_python MODULE NO_EXTRAS ${_core_srcs})
set_target_properties(snapmc_python PROPERTIES OUTPUT_NAME _snapmc LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_link_libraries(snapmc_python PRIVATE snapmc_tablegen snapmc_formats snapmc_mesher snapmc_repair snapmc_quality
                                            snapmc_tablecache snapmc_cells TBB::tbb)
target_compile_definitions(snapmc_python PRIVATE SNAPMC_VERSION="${PROJECT_VERSION}")
snapmc_set_warnings(snapmc_python)

# The pure-Python modules (and the ParaView plugin) are copied beside the core at build time.
file(GLOB _py_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/snapmc/*.py)
set(_py_outs)
foreach(_f IN LISTS _py_srcs)
  get_filename_component(_n ${_f} NAME)
  add_custom_command(OUTPUT ${_pkg}/${_n} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_f} ${_pkg}/${_n}
                     DEPENDS ${_f} VERBATIM)
  list(APPEND _py_outs ${_pkg}/${_n})
endforeach()
set(_plugin ${CMAKE_CURRENT_SOURCE_DIR}/paraview/SnapMCContour.py)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/paraview/SnapMCContour.py
                   COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_plugin} ${CMAKE_CURRENT_BINARY_DIR}/paraview/SnapMCContour.py
                   DEPENDS ${_plugin} VERBATIM)
add_custom_target(snapmc_python_files ALL DEPENDS ${_py_outs} ${CMAKE_CURRENT_BINARY_DIR}/paraview/SnapMCContour.py)
add_dependencies(snapmc_python snapmc_python_files)

# For tests/python (a sibling directory): the interpreter and the build-tree package.
set(SNAPMC_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" CACHE INTERNAL "python3 the snapmc package is built for")
set(SNAPMC_PYTHON_BUILD_DIR "${CMAKE_CURRENT_BINARY_DIR}" CACHE INTERNAL "build-tree directory holding snapmc/")

# Install: the package into the interpreter's own layout below the prefix (Debian: dist-packages;
# plain lib/, not the multiarch libdir, which Python never searches).
if(NOT SNAPMC_PYTHON_INSTALL_DIR)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                  OUTPUT_VARIABLE _platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(_platlib MATCHES "dist-packages")
    set(_site dist-packages)
  else()
    set(_site site-packages)
  endif()
  set(SNAPMC_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${_site}"
      CACHE STRING "Where `cmake --install` puts the snapmc package (relative: below the prefix)")
endif()
install(TARGETS snapmc_python LIBRARY DESTINATION ${SNAPMC_PYTHON_INSTALL_DIR}/snapmc)
install(FILES ${_py_srcs} DESTINATION ${SNAPMC_PYTHON_INSTALL_DIR}/snapmc)
install(FILES ${_plugin} DESTINATION ${CMAKE_INSTALL_DATADIR}/snapmc/paraview)
