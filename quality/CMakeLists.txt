snapmc_add_module(quality)
if(TARGET snapmc_quality)
  target_link_libraries(snapmc_quality PUBLIC snapmc_types PRIVATE CGAL::CGAL TBB::tbb)
endif()
