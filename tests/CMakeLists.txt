include(GoogleTest)
# snapmc_add_test(NAME SOURCES... LIBS libs...) : one GoogleTest executable, its tests discovered by CTest.
function(snapmc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SNAPMC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../data"
                                             SNAPMC_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  snapmc_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d IN LISTS _test_dirs)
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
