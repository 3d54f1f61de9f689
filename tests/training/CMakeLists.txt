sfvo_add_test(test_training
  SOURCES
    test_checkpoint.cpp
    test_trainer.cpp
    test_training_log.cpp
    test_stop_signal.cpp
    test_distributed.cpp
  DEPS sfvo::training sfvo::config sfvo::checkpoint)
# One rank of the distributed test, started twice by it.
sfvo_add_executable(sfvo_test_distributed_rank SOURCES distributed_rank_main.cpp DEPS sfvo::training)
target_compile_definitions(test_training PRIVATE
  SFVO_TEST_DISTRIBUTED_RANK="$<TARGET_FILE:sfvo_test_distributed_rank>")
add_dependencies(test_training sfvo_test_distributed_rank)
