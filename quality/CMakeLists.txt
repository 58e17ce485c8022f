snapmc_add_module(quality)
target_link_libraries(snapmc_quality PUBLIC snapmc_core PRIVATE CGAL::CGAL TBB::tbb)
