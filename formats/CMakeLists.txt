snapmc_add_module(formats)
target_link_libraries(snapmc_formats PUBLIC snapmc_core PRIVATE fmt::fmt ZLIB::ZLIB)
