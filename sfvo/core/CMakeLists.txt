sfvo_add_library(sfvo_core
  SOURCES
    atomic_file.cpp
    cuda_graph.cpp
    cuda_math.cpp
    cuda_memory.cpp
    environment.cpp
    error.cpp
    finite_check.cpp
    heap_reuse.cpp
    npy.cpp
    timer.cpp
    zip_checksums.cpp)
add_library(sfvo::core ALIAS sfvo_core)
if(SFVO_TORCH_HAS_CUDA)
  target_compile_definitions(sfvo_core PRIVATE SFVO_CUDA_MEMORY_STATS)
endif()
# CUDA graph capture (sfvo/core/cuda_graph.h) where LibTorch has CUDA; OFF builds it as unavailable
# (the GPU scripts' fallback build, should a new LibTorch change the capture API).
option(SFVO_ENABLE_CUDA_GRAPHS "Capture CUDA graphs where LibTorch has CUDA" ON)
if(SFVO_TORCH_HAS_CUDA AND SFVO_ENABLE_CUDA_GRAPHS)
  target_compile_definitions(sfvo_core PRIVATE SFVO_CUDA_GRAPHS)
endif()
