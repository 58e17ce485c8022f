# The search code lives with the benchmark (bench/theory); the test compiles it too.
snapmc_add_test(theory_tests
  SOURCES theory_test.cpp ${PROJECT_SOURCE_DIR}/bench/theory/snap_theory.cpp
  LIBS snapmc_mesher)
target_include_directories(theory_tests PRIVATE ${PROJECT_SOURCE_DIR}/bench/theory)
