sfvo_add_test(test_bench
  SOURCES
    ../../tools/bench/operator_count.cpp
    test_operator_count.cpp
  DEPS sfvo::core)
