set(_bench_sources main.cpp bench_common.cpp network_bench_support.cpp bench_pnp.cpp bench_match.cpp bench_sfvo.cpp
  bench_e2e.cpp bench_matmul.cpp bench_attention.cpp cuda_graph_step.cpp kernel_profile.cpp operator_count.cpp)
if(NOT SFVO_WITHOUT_OPENCV)
  list(APPEND _bench_sources bench_loader.cpp bench_precision.cpp)
endif()
sfvo_add_executable(sfvo_bench SOURCES ${_bench_sources}
  DEPS sfvo::model sfvo::solver sfvo::geometry sfvo::unimatch sfvo::checkpoint sfvo::core cxxopts::cxxopts)
if(NOT SFVO_WITHOUT_OPENCV)
  target_link_libraries(sfvo_bench PRIVATE sfvo::dataset sfvo::deploy sfvo::pipeline sfvo::experiment ${OpenCV_LIBS})
  target_compile_definitions(sfvo_bench PRIVATE SFVO_FULL_BUILD=1)
endif()
# The Kineto profiler's C++ API (--profile) changes between LibTorch releases; OFF builds without it.
option(SFVO_BENCH_PROFILER "sfvo_bench e2e --profile (LibTorch 2.x)" ON)
if(NOT SFVO_BENCH_PROFILER)
  target_compile_definitions(sfvo_bench PRIVATE SFVO_BENCH_NO_PROFILER)
endif()
