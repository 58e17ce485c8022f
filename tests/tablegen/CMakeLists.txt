snapmc_add_test(test_tablegen SOURCES test_cells.cpp test_tablegen.cpp LIBS snapmc_tablegen snapmc_cells fmt::fmt)
snapmc_add_test(test_builtin_tables SOURCES test_builtin_tables.cpp LIBS snapmc_mesher snapmc_tablegen snapmc_cells)
