sfvo_add_library(sfvo_core
  SOURCES
    atomic_file.cpp
    cuda_graph.cpp
    cuda_math.cpp
    error.cpp
    heap_reuse.cpp
    npy.cpp
    timer.cpp)
add_library(sfvo::core ALIAS sfvo_core)
if(SFVO_TORCH_HAS_CUDA)
  target_compile_definitions(sfvo_core PRIVATE SFVO_CUDA_GRAPHS)
endif()
