snapmc_add_test(test_mesher_grid
  SOURCES test_grid_mesher.cpp test_grid_real_data.cpp
  LIBS snapmc_mesher snapmc_tablegen snapmc_cells CGAL::CGAL TBB::tbb)
