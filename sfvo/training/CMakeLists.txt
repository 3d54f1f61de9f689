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
# distributed.cpp sets c10d's USE_C10D_* macros before its headers: never batched with other sources.
set_source_files_properties(distributed.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# c10d's Gloo process group needs Gloo's headers (Debian: libgloo-dev). NCCL is used where LibTorch
# is a CUDA build and nccl.h is found (PyTorch's wheels ship it under nvidia/nccl). Without Gloo's
# headers (PyTorch's bundled LibTorch ships none) the library still builds: CUDA ranks use NCCL,
# and CPU ranks are refused with a message saying why.
find_path(SFVO_GLOO_INCLUDE_DIR gloo/algorithm.h HINTS ENV GLOO_ROOT PATH_SUFFIXES include)
if(SFVO_GLOO_INCLUDE_DIR)
  target_include_directories(sfvo_training PRIVATE ${SFVO_GLOO_INCLUDE_DIR})
  target_compile_definitions(sfvo_training PRIVATE SFVO_WITH_GLOO)
else()
  message(WARNING "sfvo/training: Gloo headers not found (apt-get install libgloo-dev, or set GLOO_ROOT): "
                  "no distributed training on the CPU")
endif()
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
