snapmc_add_test(formats_surface_tests
  SOURCES surface_roundtrip_test.cpp surface_read_test.cpp surface_bad_input_test.cpp surface_atomic_test.cpp
    surface_stream_test.cpp
  LIBS snapmc_formats)
