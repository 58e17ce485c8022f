snapmc_add_test(manifold_tests SOURCES manifold_test.cpp manifold_numbering_test.cpp LIBS snapmc_mesher snapmc_quality TBB::tbb)
target_include_directories(manifold_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../quality)
