sfvo_add_test(test_geometry
  SOURCES
    test_so3_se3.cpp
    test_projection.cpp
    test_dense_correspondences.cpp
    test_flow_consistency.cpp
  DEPS sfvo::geometry sfvo::solver)
