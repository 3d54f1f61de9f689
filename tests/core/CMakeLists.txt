sfvo_add_test(test_core
  SOURCES
    test_npy.cpp
    test_atomic_file.cpp
  DEPS sfvo::core)
