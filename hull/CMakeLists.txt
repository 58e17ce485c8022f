snapmc_add_module(hull)
if(TARGET snapmc_hull)
  target_link_libraries(snapmc_hull PUBLIC CGAL::CGAL)
endif()
