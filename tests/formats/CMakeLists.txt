snapmc_add_test_dirs()
