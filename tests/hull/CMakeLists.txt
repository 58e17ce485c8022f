snapmc_add_test(test_hull SOURCES test_convex_hull.cpp LIBS snapmc_hull)
