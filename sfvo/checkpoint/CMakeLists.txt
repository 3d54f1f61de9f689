sfvo_add_library(sfvo_checkpoint
  SOURCES
    load_into.cpp
    pickle.cpp
    state_dict.cpp
    tensor_records.cpp
  DEPS sfvo::core)
add_library(sfvo::checkpoint ALIAS sfvo_checkpoint)
