# TorchScript export: traces the network (sfvo::model) into a module that sfvo_infer loads without it.
sfvo_add_library(sfvo_deploy
  SOURCES
    export.cpp
  DEPS sfvo::model sfvo::config sfvo::training sfvo::core)
add_library(sfvo::deploy ALIAS sfvo_deploy)
