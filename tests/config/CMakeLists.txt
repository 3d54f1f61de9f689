sfvo_add_test(test_config
  SOURCES
    test_json_object.cpp
    test_experiment_config.cpp
    test_shipped_configs.cpp
  DEPS sfvo::config)
target_compile_definitions(test_config PRIVATE SFVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
