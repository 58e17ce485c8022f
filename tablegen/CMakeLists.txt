snapmc_add_module(tablegen)
if(TARGET snapmc_tablegen)
  target_link_libraries(snapmc_tablegen PUBLIC snapmc_cells PRIVATE snapmc_hull CGAL::CGAL TBB::tbb fmt::fmt)
endif()

# Build-time generator of the mesher's compiled-in tables.
add_executable(snapmc_emit_builtin_tables tools/emit_builtin_tables.cpp)
target_link_libraries(snapmc_emit_builtin_tables PRIVATE snapmc_tablegen snapmc_cells fmt::fmt)
