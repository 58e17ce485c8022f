snapmc_add_test(pillow_tests SOURCES pillows_test.cpp LIBS snapmc_mesher snapmc_quality snapmc_tablegen snapmc_cells CGAL::CGAL TBB::tbb)
target_include_directories(pillow_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../quality ${CMAKE_CURRENT_SOURCE_DIR}/../mesher_grid)
