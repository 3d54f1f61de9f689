sfvo_add_executable(sfvo_bench
  SOURCES
    main.cpp
    bench_pnp.cpp
    bench_match.cpp
  DEPS sfvo::solver sfvo::geometry sfvo::core cxxopts::cxxopts ${OpenCV_LIBS})
target_link_libraries(sfvo_bench PRIVATE sfvo::unimatch sfvo::checkpoint)
if(SFVO_TORCH_HAS_CUDA)
  target_compile_definitions(sfvo_bench PRIVATE SFVO_BENCH_CUDA_STATS)
endif()
