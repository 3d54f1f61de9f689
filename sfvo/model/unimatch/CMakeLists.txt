# The fused norms as TorchScript operators (norm_operators.h): their own small library, so that
# sfvo_infer can run an export that holds them without linking the network.
sfvo_add_library(sfvo_norm_operators SOURCES norm_operators.cpp DEPS sfvo::core)
add_library(sfvo::norm_operators ALIAS sfvo_norm_operators)

# The network alone needs only LibTorch (it builds on the GPU machine without OpenCV).
sfvo_add_library(sfvo_unimatch
  SOURCES
    attention.cpp
    backbone.cpp
    input_padder.cpp
    instance_norm.cpp
    layer_norm.cpp
    matching.cpp
    options.cpp
    position.cpp
    propagation.cpp
    transformer.cpp
    unimatch.cpp
    upsampler.cpp
  DEPS sfvo::norm_operators sfvo::checkpoint sfvo::core)
add_library(sfvo::unimatch ALIAS sfvo_unimatch)

# The fused instance-norm and layer-norm kernels: their own target, compiled by nvcc without LibTorch's headers
# (their *_cuda.h headers keep LibTorch out of it), as the solver's kernel is.
if(SFVO_CUDA_KERNELS)
  add_library(sfvo_unimatch_cuda STATIC instance_norm_cuda.cu layer_norm_cuda.cu)
  target_include_directories(sfvo_unimatch_cuda PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_features(sfvo_unimatch_cuda PUBLIC cuda_std_17)
  set_target_properties(sfvo_unimatch_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(sfvo_norm_operators PRIVATE sfvo_unimatch_cuda)
  target_compile_definitions(sfvo_norm_operators PRIVATE SFVO_WITH_CUDA_KERNELS)
endif()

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
