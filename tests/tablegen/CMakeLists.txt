snapmc_add_test(tablegen_tests SOURCES tablegen_test.cpp LIBS snapmc_tablegen snapmc_cells fmt::fmt)
