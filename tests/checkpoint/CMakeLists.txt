sfvo_add_test(test_checkpoint
  SOURCES
    test_pickle.cpp
    test_state_dict.cpp
    test_torch_save_zip.cpp
  DEPS sfvo::checkpoint sfvo::core)
