set(_solver_tests
  test_fused_pnp.cpp
  test_pnp_recovery.cpp
  test_pnp_degenerate.cpp
  test_pnp_gradients.cpp
  test_procrustes.cpp
  test_pose_covariance.cpp)
if(NOT SFVO_WITHOUT_OPENCV)
  list(APPEND _solver_tests test_pnp_vs_opencv.cpp)
endif()
sfvo_add_test(test_solver SOURCES ${_solver_tests} DEPS sfvo::solver sfvo::geometry ${OpenCV_LIBS})
