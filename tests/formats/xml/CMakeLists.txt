snapmc_add_test(formats_xml_tests
  SOURCES base64_test.cpp pvtu_test.cpp raw_nrrd_test.cpp vtk_xml_test.cpp vtp_test.cpp
  LIBS snapmc_formats ZLIB::ZLIB)
# The VTP functions and the base64 codec are internal (formats/src/detail).
target_include_directories(formats_xml_tests PRIVATE ${PROJECT_SOURCE_DIR}/formats/src)
