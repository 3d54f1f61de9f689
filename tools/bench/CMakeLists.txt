sfvo_add_executable(sfvo_bench
  SOURCES
    main.cpp
    bench_pnp.cpp
    bench_loader.cpp
  DEPS sfvo::dataset sfvo::solver sfvo::geometry sfvo::core cxxopts::cxxopts ${OpenCV_LIBS})
