snapmc_add_module(mesher)
if(TARGET snapmc_mesher)
  target_link_libraries(snapmc_mesher PUBLIC snapmc_types PRIVATE TBB::tbb)
endif()
