# The tablecache library is compiled into the test until the top-level CMakeLists adds it.
if(TARGET snapmc_tablecache)
  set(_tc_libs snapmc_tablecache)
  set(_tc_srcs "")
else()
  file(GLOB _tc_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tablecache/src/*.cpp)
  set(_tc_libs snapmc_tablegen snapmc_cells snapmc_formats)
endif()
snapmc_add_test(test_mesher_unstructured
  SOURCES test_unstructured_basic.cpp test_unstructured_poly.cpp test_unstructured_real.cpp ${_tc_srcs}
  LIBS snapmc_mesher ${_tc_libs} snapmc_cells snapmc_formats CGAL::CGAL TBB::tbb)
if(NOT TARGET snapmc_tablecache)
  target_include_directories(test_mesher_unstructured PRIVATE ${PROJECT_SOURCE_DIR}/tablecache/include)
endif()
# Generated tables (the hexagonal prism takes a minute) are cached across test runs here.
target_compile_definitions(test_mesher_unstructured PRIVATE SNAPMC_TABLE_CACHE="${CMAKE_CURRENT_BINARY_DIR}/table-cache")
