add_executable(bench_quality bench_quality.cpp)
target_link_libraries(bench_quality PRIVATE snapmc_formats CGAL::CGAL)
snapmc_set_warnings(bench_quality)
