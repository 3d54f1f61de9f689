sfvo_add_library(sfvo_solver
  SOURCES
    fused_pnp.cpp
    pnp.cpp
    pnp_options.cpp
    pose_covariance.cpp
    procrustes.cpp
  DEPS sfvo::geometry sfvo::core)
add_library(sfvo::solver ALIAS sfvo_solver)

# The fused solver's kernel: its own target, compiled by nvcc without LibTorch's headers or the
# C++ warning flags (fused_pnp_cuda.h keeps LibTorch out of it).
if(SFVO_CUDA_KERNELS)
  add_library(sfvo_solver_cuda STATIC fused_pnp_cuda.cu)
  target_include_directories(sfvo_solver_cuda PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_features(sfvo_solver_cuda PUBLIC cuda_std_17)
  set_target_properties(sfvo_solver_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(sfvo_solver PRIVATE sfvo_solver_cuda)
  target_compile_definitions(sfvo_solver PRIVATE SFVO_WITH_CUDA_KERNELS)
endif()
