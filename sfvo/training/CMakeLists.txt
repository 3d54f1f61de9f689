sfvo_add_library(sfvo_training
  SOURCES
    training_options.cpp
  DEPS sfvo::loss sfvo::core)
add_library(sfvo::training ALIAS sfvo_training)
