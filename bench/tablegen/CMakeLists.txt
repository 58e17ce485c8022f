add_executable(bench_tablegen bench_tablegen.cpp)
target_link_libraries(bench_tablegen PRIVATE snapmc_tablegen snapmc_cells fmt::fmt)
