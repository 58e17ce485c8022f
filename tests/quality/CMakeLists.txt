snapmc_add_test(quality_tests SOURCES analyze_test.cpp distance_test.cpp svg_test.cpp LIBS snapmc_quality)
