add_subdirectory(bench)
sfvo_add_executable(sfvo_synth SOURCES sfvo_synth.cpp DEPS sfvo::dataset sfvo::core cxxopts::cxxopts)
