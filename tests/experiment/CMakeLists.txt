sfvo_add_test(test_experiment
  SOURCES
    test_train_experiment.cpp
    ../dataset/synth_fixture.cpp
  DEPS sfvo::experiment sfvo::config sfvo::dataset nlohmann_json::nlohmann_json)
