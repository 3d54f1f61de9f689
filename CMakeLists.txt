cmake_minimum_required(VERSION 3.18)
project(sfvo VERSION 0.1.0 LANGUAGES CXX)

# Every dependency comes from Debian's packages (see tools/install_deps.sh). On the GPU machine the
# same sources build against PyTorch's bundled LibTorch 2.x (docs/gpu.md).
option(SFVO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SFVO_BUILD_TOOLS "Build the command line programs" ON)
# Only core, geometry and the solver, with LibTorch, cxxopts and Catch2 alone: the GPU machine's
# first check (tools/gpu/solver_check.sh), before the full GPU build has its OpenCV.
option(SFVO_SOLVER_ONLY "Build only the libraries that need no OpenCV" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(cmake/SfvoTargets.cmake)

add_subdirectory(sfvo/core)
add_subdirectory(sfvo/geometry)
add_subdirectory(sfvo/solver)
if(NOT SFVO_SOLVER_ONLY)
  add_subdirectory(sfvo/dataset)
  add_subdirectory(sfvo/eval)
  add_subdirectory(sfvo/loss)
  add_subdirectory(sfvo/pipeline)
  add_subdirectory(infer)
endif()

if(SFVO_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(SFVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
