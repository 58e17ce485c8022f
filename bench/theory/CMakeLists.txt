# bench_theory: SnapMC quality bounds (paper Table 1) by exhaustive search; see snap_theory.hpp.
add_executable(bench_theory bench_theory.cpp snap_theory.cpp)
target_link_libraries(bench_theory PRIVATE snapmc_mesher fmt::fmt)
snapmc_set_warnings(bench_theory)
