# Big volumes end to end: streamed meshing (one process) and MPI meshing (mpirun) give the
# in-memory output byte for byte.
add_test(NAME big.streamed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stream_test.sh $<TARGET_FILE:snapmc>
         ${PROJECT_SOURCE_DIR}/tests/data)
set_tests_properties(big.streamed PROPERTIES TIMEOUT 600)
add_test(NAME big.mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh $<TARGET_FILE:snapmc>
         ${PROJECT_SOURCE_DIR}/tests/data ${SNAPMC_HAVE_MPI})
# skipped (exit 77) when the build has no MPI or mpirun is missing, with the reason printed
set_tests_properties(big.mpi PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
add_test(NAME big.mpi_partitioned COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_partitioned_test.sh $<TARGET_FILE:snapmc>
         ${PROJECT_SOURCE_DIR}/tests/data ${SNAPMC_HAVE_MPI})
set_tests_properties(big.mpi_partitioned PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
