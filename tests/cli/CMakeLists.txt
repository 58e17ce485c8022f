# End-to-end tests of the snapmc executable: commands, outputs and error behaviour.
add_test(NAME cli.end_to_end COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:snapmc>
         ${CMAKE_CURRENT_SOURCE_DIR}/../data)
set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 300)
