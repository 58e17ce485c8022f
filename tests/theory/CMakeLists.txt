# The search code lives with the benchmark (bench/theory); the test compiles it too.
snapmc_add_test(test_theory
  SOURCES test_theory.cpp ${PROJECT_SOURCE_DIR}/bench/theory/snap_theory.cpp
  LIBS snapmc_mesher)
target_include_directories(test_theory PRIVATE ${PROJECT_SOURCE_DIR}/bench/theory)
