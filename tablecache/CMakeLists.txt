# Tables generated on demand for the unstructured mesher (hexagonal prisms, polyhedra), cached in
# memory and optionally on disk as .xit. Kept out of mesher/ so that the mesher never runs a hull.
snapmc_add_module(tablecache)
target_link_libraries(snapmc_tablecache PUBLIC snapmc_mesher snapmc_tablegen snapmc_cells snapmc_formats)
