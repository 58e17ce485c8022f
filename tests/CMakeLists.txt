include(GoogleTest)
# snapmc_add_test(NAME SOURCES... LIBS libs...) : one GoogleTest executable, its tests discovered by CTest.
function(snapmc_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SNAPMC_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
                                             SNAPMC_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  snapmc_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# snapmc_add_test_dirs([FILTER]): add_subdirectory for every folder beside the calling CMakeLists
# that has one of its own. Test folders mirror the modules (tests/mesher/grid tests mesher/src/grid).
function(snapmc_add_test_dirs)
  file(GLOB _dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
  foreach(_d IN LISTS _dirs)
    get_filename_component(_name ${_d} NAME)
    if(ARGV0 AND SNAPMC_ONLY_TESTS AND NOT _name IN_LIST SNAPMC_ONLY_TESTS)
      continue()
    endif()
    if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
      add_subdirectory(${_d})
    endif()
  endforeach()
endfunction()

set(SNAPMC_ONLY_TESTS "" CACHE STRING "Top-level test folders to build (default: all), e.g. 'hull;tablegen'")
snapmc_add_test_dirs(FILTER)
