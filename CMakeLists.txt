cmake_minimum_required(VERSION 3.18)
project(sfvo VERSION 0.1.0 LANGUAGES CXX)

# Every dependency comes from Debian's packages (see tools/install_deps.sh). On the GPU machine the
# same sources build against PyTorch's bundled LibTorch 2.x (docs/gpu.md).
option(SFVO_BUILD_TESTS "Build the Catch2 test suite" ON)
option(SFVO_BUILD_TOOLS "Build the command line programs" ON)
# Only what needs no OpenCV, Eigen or yaml-cpp (core, geometry, solver, checkpoint, UniMatch), with
# LibTorch, cxxopts and Catch2 alone: the GPU machine's check (tools/gpu/solver_check.sh) until the
# full GPU build carries its own OpenCV.
option(SFVO_WITHOUT_OPENCV "Build only the libraries that need no OpenCV" OFF)
option(SFVO_BUILD_FUZZERS "Build the libFuzzer targets (clang only; not part of CI)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(cmake/SfvoTargets.cmake)

add_subdirectory(sfvo/core)
add_subdirectory(sfvo/geometry)
add_subdirectory(sfvo/solver)
add_subdirectory(sfvo/checkpoint)
add_subdirectory(sfvo/model/unimatch)
add_subdirectory(sfvo/loss)
add_subdirectory(sfvo/model)
if(NOT SFVO_WITHOUT_OPENCV)
  add_subdirectory(sfvo/dataset)
  add_subdirectory(sfvo/eval)
  add_subdirectory(sfvo/training)
  add_subdirectory(sfvo/config)
  add_subdirectory(sfvo/pipeline)
  add_subdirectory(sfvo/experiment)
  add_subdirectory(sfvo/deploy)
endif()

# The programs. The tests run several of them; the fuzz build (tools/fuzz.sh) has none, since its
# instrumented libraries link only into the fuzz targets.
if(SFVO_BUILD_TESTS AND NOT SFVO_BUILD_TOOLS)
  message(FATAL_ERROR "SFVO_BUILD_TESTS=ON needs SFVO_BUILD_TOOLS=ON: the tests run the programs")
endif()
if(SFVO_BUILD_TOOLS)
  if(NOT SFVO_WITHOUT_OPENCV)
    add_subdirectory(train)
    add_subdirectory(infer)
  endif()
  add_subdirectory(tools)
endif()

if(SFVO_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(SFVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
