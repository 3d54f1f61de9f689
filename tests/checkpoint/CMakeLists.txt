sfvo_add_test(test_checkpoint
  SOURCES
    test_pickle.cpp
    test_state_dict.cpp
  DEPS sfvo::checkpoint sfvo::core)
