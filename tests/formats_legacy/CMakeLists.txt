snapmc_add_test(test_formats_legacy
  SOURCES test_vtk_legacy.cpp test_gmsh.cpp test_structured_points.cpp
  LIBS snapmc_formats)
