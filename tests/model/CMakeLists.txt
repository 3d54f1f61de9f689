sfvo_add_test(test_model
  SOURCES
    test_unimatch_attention.cpp
    test_unimatch_parity.cpp
    test_unimatch_sizes.cpp
  DEPS sfvo::unimatch sfvo::checkpoint sfvo::core)
