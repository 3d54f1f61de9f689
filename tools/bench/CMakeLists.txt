sfvo_add_executable(sfvo_bench
  SOURCES
    main.cpp
    bench_pnp.cpp
  DEPS sfvo::solver sfvo::geometry sfvo::core cxxopts::cxxopts ${OpenCV_LIBS})
if(NOT SFVO_SOLVER_ONLY)
  target_compile_definitions(sfvo_bench PRIVATE SFVO_HAVE_OPENCV=1)
endif()
