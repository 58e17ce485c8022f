snapmc_add_test(mesher_unstructured_tests
  SOURCES unstructured_basic_test.cpp unstructured_poly_test.cpp unstructured_real_test.cpp partitioned_test.cpp
  LIBS snapmc_mesher snapmc_tablecache snapmc_tablegen snapmc_cells snapmc_formats CGAL::CGAL TBB::tbb)
# Generated tables (the hexagonal prism takes a minute) are cached across test runs here.
target_compile_definitions(mesher_unstructured_tests PRIVATE SNAPMC_TABLE_CACHE="${CMAKE_CURRENT_BINARY_DIR}/table-cache")
