snapmc_add_module(hull)
target_link_libraries(snapmc_hull PUBLIC CGAL::CGAL)
