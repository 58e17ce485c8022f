snapmc_add_test(mesher_grid_tests
  SOURCES grid_mesher_test.cpp grid_real_data_test.cpp reference_mesher.cpp reference_mesher_test.cpp keep_components_test.cpp cell_mask_test.cpp streaming_test.cpp
  LIBS snapmc_mesher snapmc_quality snapmc_tablegen snapmc_cells CGAL::CGAL TBB::tbb)
