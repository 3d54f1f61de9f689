sfvo_add_library(sfvo_solver
  SOURCES
    pnp.cpp
    pnp_options.cpp
    pose_covariance.cpp
    procrustes.cpp
  DEPS sfvo::geometry sfvo::core)
add_library(sfvo::solver ALIAS sfvo_solver)
