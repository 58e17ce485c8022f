snapmc_add_module(tablegen)
target_link_libraries(snapmc_tablegen PUBLIC snapmc_cells PRIVATE snapmc_hull CGAL::CGAL TBB::tbb fmt::fmt)

