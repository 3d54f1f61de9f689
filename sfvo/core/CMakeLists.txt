sfvo_add_library(sfvo_core
  SOURCES
    atomic_file.cpp
    cuda_math.cpp
    error.cpp
    heap_reuse.cpp
    npy.cpp
    timer.cpp)
add_library(sfvo::core ALIAS sfvo_core)
