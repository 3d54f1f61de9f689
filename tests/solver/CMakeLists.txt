sfvo_add_test(test_solver
  SOURCES
    test_pnp_recovery.cpp
    test_pnp_degenerate.cpp
    test_pnp_gradients.cpp
    test_procrustes.cpp
  DEPS sfvo::solver sfvo::geometry ${OpenCV_LIBS})
