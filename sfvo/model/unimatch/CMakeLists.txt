sfvo_add_library(sfvo_unimatch
  SOURCES
    attention.cpp
    backbone.cpp
    correspondence_io.cpp
    input_padder.cpp
    matcher.cpp
    matching.cpp
    options.cpp
    position.cpp
    propagation.cpp
    transformer.cpp
    unimatch.cpp
    upsampler.cpp
    visualize.cpp
  DEPS sfvo::checkpoint sfvo::core ${OpenCV_LIBS})
add_library(sfvo::unimatch ALIAS sfvo_unimatch)
