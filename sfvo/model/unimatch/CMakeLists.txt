# The network alone needs only LibTorch (it builds on the GPU machine without OpenCV).
sfvo_add_library(sfvo_unimatch
  SOURCES
    attention.cpp
    backbone.cpp
    input_padder.cpp
    matching.cpp
    options.cpp
    position.cpp
    propagation.cpp
    transformer.cpp
    unimatch.cpp
    upsampler.cpp
  DEPS sfvo::checkpoint sfvo::core)
add_library(sfvo::unimatch ALIAS sfvo_unimatch)

# Image in, correspondence files and pictures out: what sfvo_match adds on top.
if(NOT SFVO_WITHOUT_OPENCV)
  sfvo_add_library(sfvo_unimatch_io
    SOURCES
      correspondence_io.cpp
      matcher.cpp
      visualize.cpp
    DEPS sfvo::unimatch sfvo::checkpoint sfvo::core ${OpenCV_LIBS})
  add_library(sfvo::unimatch_io ALIAS sfvo_unimatch_io)
endif()
