snapmc_add_test(mesher_tet_field_tests
  SOURCES tet_field_test.cpp sliver_meshes_test.cpp
  LIBS snapmc_mesher snapmc_formats TBB::tbb)
