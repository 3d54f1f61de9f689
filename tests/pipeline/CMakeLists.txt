sfvo_add_test(test_pipeline
  SOURCES
    ../dataset/synth_fixture.cpp
    sequence_fixture.cpp
    test_cuda_graph_network.cpp
    test_make_correspondence_source.cpp
    test_network_correspondences.cpp
    test_odometry.cpp
    test_sfvo_infer_binary.cpp
  DEPS sfvo::pipeline)
target_compile_definitions(test_pipeline PRIVATE SFVO_INFER_BINARY="$<TARGET_FILE:sfvo_infer>")
add_dependencies(test_pipeline sfvo_infer)
