snapmc_add_module(cells)
target_link_libraries(snapmc_cells PUBLIC snapmc_core PRIVATE snapmc_hull fmt::fmt)
