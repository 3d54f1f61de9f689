add_subdirectory(bench)

sfvo_add_executable(sfvo_pnp_demo SOURCES sfvo_pnp_demo.cpp DEPS sfvo::solver cxxopts::cxxopts)
