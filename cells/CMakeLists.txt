snapmc_add_module(cells)
if(TARGET snapmc_cells)
  target_link_libraries(snapmc_cells PUBLIC snapmc_hull PRIVATE fmt::fmt)
endif()
