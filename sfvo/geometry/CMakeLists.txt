sfvo_add_library(sfvo_geometry
  SOURCES
    stereo_camera.cpp
  DEPS sfvo::core)
add_library(sfvo::geometry ALIAS sfvo_geometry)
