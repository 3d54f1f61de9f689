sfvo_add_executable(sfvo_train SOURCES sfvo_train.cpp DEPS sfvo::experiment cxxopts::cxxopts)
