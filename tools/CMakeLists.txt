# add_subdirectory(bench)  # eval branch only: bench_pnp.cpp is the lead's and not there yet
sfvo_add_executable(sfvo_eval SOURCES sfvo_eval.cpp DEPS sfvo::eval cxxopts::cxxopts)
