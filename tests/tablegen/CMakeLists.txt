snapmc_add_test(test_tablegen SOURCES test_cells.cpp test_tablegen.cpp LIBS snapmc_tablegen snapmc_cells fmt::fmt)
