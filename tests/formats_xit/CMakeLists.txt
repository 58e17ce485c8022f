snapmc_add_test(test_formats_xit SOURCES test_xit.cpp LIBS snapmc_formats)

# Round trips of generated tables, in their own executable so that the format tests above never
# depend on the table generator building.
if(TARGET snapmc_tablegen AND TARGET snapmc_cells)
  snapmc_add_test(test_formats_xit_generated SOURCES test_xit_generated.cpp
                  LIBS snapmc_formats snapmc_tablegen snapmc_cells)
endif()
