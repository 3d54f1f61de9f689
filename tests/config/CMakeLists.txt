sfvo_add_test(test_config
  SOURCES
    test_json_object.cpp
    test_experiment_config.cpp
  DEPS sfvo::config)
