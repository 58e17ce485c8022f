snapmc_add_test(formats_xit_tests SOURCES xit_test.cpp LIBS snapmc_formats)

# Round trips of generated tables, in their own executable so that the format tests above never
# depend on the table generator building.
snapmc_add_test(formats_xit_generated_tests SOURCES xit_generated_test.cpp
                LIBS snapmc_formats snapmc_tablegen snapmc_cells)
