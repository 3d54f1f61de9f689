add_subdirectory(bench)

sfvo_add_executable(sfvo_pnp_demo SOURCES sfvo_pnp_demo.cpp DEPS sfvo::solver cxxopts::cxxopts)
if(NOT SFVO_WITHOUT_OPENCV)
  sfvo_add_executable(sfvo_eval SOURCES sfvo_eval.cpp DEPS sfvo::eval cxxopts::cxxopts)
  sfvo_add_executable(sfvo_synth SOURCES sfvo_synth.cpp DEPS sfvo::dataset sfvo::core cxxopts::cxxopts)
  sfvo_add_executable(sfvo_export SOURCES sfvo_export.cpp DEPS sfvo::deploy cxxopts::cxxopts)
  sfvo_add_executable(sfvo_match SOURCES sfvo_match.cpp DEPS sfvo::unimatch_io sfvo::unimatch sfvo::checkpoint sfvo::core cxxopts::cxxopts)
endif()
