# The Python package's pytest suites, one CTest entry per file (so `ctest -j2` runs them side by
# side), against the build tree's package (PYTHONPATH=build/python) and the built `snapmc` tool.
# Optional pieces (meshio, scikit-image, ParaView) are skipped inside the tests, with a message.
if(NOT SNAPMC_PYTHON_EXECUTABLE OR NOT TARGET snapmc_python)
  message(STATUS "python tests: skipped (the snapmc Python package is not built)")
  return()
endif()
execute_process(COMMAND "${SNAPMC_PYTHON_EXECUTABLE}" -c "import pytest" RESULT_VARIABLE _pytest_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _pytest_rc EQUAL 0)
  message(STATUS "python tests: skipped (${SNAPMC_PYTHON_EXECUTABLE} has no pytest: apt-get install python3-pytest)")
  return()
endif()
file(GLOB _py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(_t IN LISTS _py_tests)
  get_filename_component(_name ${_t} NAME_WE)
  add_test(NAME python_${_name}
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${SNAPMC_PYTHON_BUILD_DIR} SNAPMC_CLI=$<TARGET_FILE:snapmc>
                   SNAPMC_TEST_DATA=${PROJECT_SOURCE_DIR}/tests/data PYTHONDONTWRITEBYTECODE=1
                   ${SNAPMC_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider -rs
                   --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_${_name} ${_t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${_name} PROPERTIES TIMEOUT 300 LABELS python)
endforeach()
