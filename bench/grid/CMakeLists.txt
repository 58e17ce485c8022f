add_executable(bench_grid bench_grid.cpp)
target_link_libraries(bench_grid PRIVATE snapmc_mesher snapmc_tablegen TBB::tbb)
snapmc_set_warnings(bench_grid)
target_compile_definitions(bench_grid PRIVATE SNAPMC_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
