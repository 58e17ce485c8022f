snapmc_add_test(formats_stream_tests
  SOURCES stream_formats_test.cpp stream_errors_test.cpp
  LIBS snapmc_formats ZLIB::ZLIB)
