sfvo_add_library(sfvo_geometry
  SOURCES
    dense_correspondences.cpp
    flow_consistency.cpp
    projection.cpp
    se3.cpp
    so3.cpp
    stereo_camera.cpp
  DEPS sfvo::core)
add_library(sfvo::geometry ALIAS sfvo_geometry)
