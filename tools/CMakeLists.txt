if(TARGET sfvo::solver)  # sfvo_bench needs the solver (bench_pnp.cpp); skip it on branches without
  add_subdirectory(bench)
endif()
sfvo_add_executable(sfvo_match SOURCES sfvo_match.cpp DEPS sfvo::unimatch sfvo::checkpoint sfvo::core cxxopts::cxxopts)
