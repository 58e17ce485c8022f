# Tests of the mesher module as a whole (compiled-in tables); the meshers have their own folders.
snapmc_add_test(mesher_tests SOURCES builtin_tables_test.cpp snap_rule_test.cpp LIBS snapmc_mesher snapmc_tablegen snapmc_cells)
snapmc_add_test_dirs()
