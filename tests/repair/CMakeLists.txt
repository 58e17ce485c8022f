snapmc_add_test(repair_tests SOURCES manifold_test.cpp manifold_numbering_test.cpp pillows_test.cpp
                        manifold_oracle_test.cpp reference_manifold.cpp reference_pillows.cpp
                LIBS snapmc_repair snapmc_mesher snapmc_quality snapmc_tablegen snapmc_cells CGAL::CGAL TBB::tbb)
target_include_directories(repair_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/quality ${PROJECT_SOURCE_DIR}/tests/mesher/grid)
