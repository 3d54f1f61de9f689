sfvo_add_library(sfvo_config
  SOURCES
    json_object.cpp
    experiment_config.cpp
    training_section.cpp
    solver_section.cpp
    model_section.cpp
    data_section.cpp
  DEPS sfvo::model sfvo::dataset sfvo::training sfvo::solver sfvo::core nlohmann_json::nlohmann_json)
add_library(sfvo::config ALIAS sfvo_config)
