snapmc_add_test(cells_tests SOURCES cells_test.cpp LIBS snapmc_cells snapmc_tablegen fmt::fmt)
