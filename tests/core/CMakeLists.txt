sfvo_add_test(test_core
  SOURCES
    test_npy.cpp
    test_atomic_file.cpp
    test_heap_reuse.cpp
    test_exported_names.cpp
    test_cuda_graph.cpp
    test_cuda_memory.cpp
    test_zip_checksums.cpp
    test_median.cpp
    test_finite_check.cpp
    test_environment.cpp
  DEPS sfvo::core)
