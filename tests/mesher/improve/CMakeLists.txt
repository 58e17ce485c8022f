snapmc_add_test(mesher_improve_tests
  SOURCES grid_field_test.cpp improve_test.cpp
  LIBS snapmc_mesher snapmc_repair snapmc_quality snapmc_tablegen CGAL::CGAL TBB::tbb)
target_include_directories(mesher_improve_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/mesher/grid ${PROJECT_SOURCE_DIR}/tests/mesher/tet_field)
