sfvo_add_library(sfvo_solver
  SOURCES
    pnp.cpp
    pnp_options.cpp
    procrustes.cpp
  DEPS sfvo::geometry sfvo::core)
add_library(sfvo::solver ALIAS sfvo_solver)
