snapmc_add_test(formats_legacy_tests
  SOURCES vtk_legacy_test.cpp gmsh_test.cpp structured_points_test.cpp
  LIBS snapmc_formats)
