snapmc_add_test(hull_tests SOURCES convex_hull_test.cpp LIBS snapmc_hull)
