# Shared build settings, carried by interface targets rather than global flags.

find_package(Torch REQUIRED)
find_package(cxxopts REQUIRED)
find_package(Threads REQUIRED)
if(NOT SFVO_WITHOUT_OPENCV)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d video)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(yaml-cpp REQUIRED)
endif()

# C++17 and warnings for every sfvo target.
add_library(sfvo_options INTERFACE)
target_compile_features(sfvo_options INTERFACE cxx_std_17)
target_compile_options(sfvo_options INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
target_include_directories(sfvo_options INTERFACE ${PROJECT_SOURCE_DIR})

# LibTorch with its required flags (the libstdc++ ABI define travels with the torch target).
add_library(sfvo_torch INTERFACE)
target_link_libraries(sfvo_torch INTERFACE ${TORCH_LIBRARIES})
if(TORCH_CXX_FLAGS)
  separate_arguments(_sfvo_torch_flags UNIX_COMMAND "${TORCH_CXX_FLAGS}")
  target_compile_options(sfvo_torch INTERFACE ${_sfvo_torch_flags})
endif()
if(TARGET torch_cuda OR TORCH_CUDA_LIBRARIES)
  set(SFVO_TORCH_HAS_CUDA ON)
else()
  set(SFVO_TORCH_HAS_CUDA OFF)
endif()

# The fused solver's CUDA kernel (sfvo/solver/fused_pnp_cuda.cu) where LibTorch has CUDA and nvcc
# is there; without it the solver runs on CUDA through tensor ops (slower at small batches).
option(SFVO_ENABLE_CUDA_KERNELS "Compile the project's own CUDA kernels when a CUDA LibTorch and nvcc are found" ON)
set(SFVO_CUDA_KERNELS OFF)
if(SFVO_TORCH_HAS_CUDA AND SFVO_ENABLE_CUDA_KERNELS)
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 80 90)  # A100, H100 / H200
    endif()
    # One CUDA runtime in the process: the shared one, as LibTorch's.
    set(CMAKE_CUDA_RUNTIME_LIBRARY Shared)
    enable_language(CUDA)
    set(SFVO_CUDA_KERNELS ON)
  endif()
endif()
message(STATUS "sfvo: LibTorch ${Torch_VERSION}, CUDA build: ${SFVO_TORCH_HAS_CUDA}, own CUDA kernels: ${SFVO_CUDA_KERNELS}")

# One precompiled header for the LibTorch headers, built once and reused by every target: a
# LibTorch translation unit takes tens of seconds on CI's two cores without it.
add_library(sfvo_pch STATIC ${PROJECT_SOURCE_DIR}/cmake/pch_anchor.cpp)
target_link_libraries(sfvo_pch PUBLIC sfvo_options sfvo_torch)
target_precompile_headers(sfvo_pch PRIVATE <torch/torch.h> <vector> <string> <memory>)

# Unity builds: each target's sources compiled a batch at a time as one translation unit. With
# the LibTorch PCH a translation unit still costs 6-8 s before its own code (GCC instantiates and
# optimises what the LibTorch headers use, again in every unit: an empty one takes 6.3 s at -O2),
# so one unit per source file spent half the build on that. Off for quicker single-file rebuilds.
option(SFVO_UNITY_BUILD "Compile each target's sources in batches (faster full builds)" ON)
set(SFVO_UNITY_BATCH_SIZE 8 CACHE STRING "Sources per unity translation unit")

function(_sfvo_target_defaults name)
  target_precompile_headers(${name} REUSE_FROM sfvo_pch)
  if(SFVO_UNITY_BUILD)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${SFVO_UNITY_BATCH_SIZE})
  endif()
endfunction()

# sfvo_add_library(NAME sources... DEPS targets...): a library of the sfvo/ tree, sharing the PCH.
function(sfvo_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_link_libraries(${name} PUBLIC sfvo_options sfvo_torch ${ARG_DEPS})
  _sfvo_target_defaults(${name})
endfunction()

# sfvo_add_executable(NAME sources... DEPS targets...): a thin program over the libraries.
function(sfvo_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE sfvo_options sfvo_torch ${ARG_DEPS})
  _sfvo_target_defaults(${name})
endfunction()
