# The SFVO network and its training objective need only LibTorch (they build on the GPU machine).
sfvo_add_library(sfvo_model
  SOURCES
    confidence_head.cpp
    sfvo_network.cpp
    sfvo_objective.cpp
    unimatch_import.cpp
  DEPS sfvo::unimatch sfvo::checkpoint sfvo::solver sfvo::loss sfvo::geometry sfvo::core)
add_library(sfvo::model ALIAS sfvo_model)
