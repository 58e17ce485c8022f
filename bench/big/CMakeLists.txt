# Big volumes: the generator of the streamed / MPI benchmark's volume (run.py drives it).
add_executable(bench_big_volume make_volume.cpp)
target_link_libraries(bench_big_volume PRIVATE TBB::tbb)
snapmc_set_warnings(bench_big_volume)
