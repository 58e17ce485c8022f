snapmc_add_module(formats)
if(TARGET snapmc_formats)
  target_link_libraries(snapmc_formats PUBLIC snapmc_types fmt::fmt PRIVATE ZLIB::ZLIB)
endif()
