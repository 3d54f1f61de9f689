sfvo_add_library(sfvo_training
  SOURCES
    training_options.cpp
    lr_schedule.cpp
    stop_signal.cpp
    checkpoint.cpp
    training_log.cpp
    progress_bar.cpp
    distributed.cpp
    trainer.cpp
  DEPS sfvo::loss sfvo::core nlohmann_json::nlohmann_json ${OpenCV_LIBS})
add_library(sfvo::training ALIAS sfvo_training)

# c10d's Gloo headers include Gloo's own (Debian: libgloo-dev). NCCL is used where LibTorch is a
# CUDA build and nccl.h is found (PyTorch's wheels ship it under nvidia/nccl); otherwise CUDA
# tensors go through Gloo.
find_path(SFVO_GLOO_INCLUDE_DIR gloo/algorithm.h)
if(NOT SFVO_GLOO_INCLUDE_DIR)
  message(FATAL_ERROR "sfvo/training needs Gloo's headers (Debian: apt-get install libgloo-dev)")
endif()
target_include_directories(sfvo_training PRIVATE ${SFVO_GLOO_INCLUDE_DIR})
if(SFVO_TORCH_HAS_CUDA)
  find_path(SFVO_NCCL_INCLUDE_DIR nccl.h HINTS ENV NCCL_ROOT ENV NCCL_HOME PATH_SUFFIXES include)
  if(SFVO_NCCL_INCLUDE_DIR)
    target_include_directories(sfvo_training PRIVATE ${SFVO_NCCL_INCLUDE_DIR})
    target_compile_definitions(sfvo_training PRIVATE SFVO_WITH_NCCL)
    message(STATUS "sfvo/training: ProcessGroupNCCL enabled (${SFVO_NCCL_INCLUDE_DIR})")
  else()
    message(STATUS "sfvo/training: nccl.h not found (set NCCL_ROOT); CUDA ranks use Gloo")
  endif()
endif()
