sfvo_add_test(test_dataset
  SOURCES
    synth_fixture.cpp
    test_gt_codecs.cpp
    test_euroc.cpp
    test_kitti.cpp
    test_renderer.cpp
    test_rig.cpp
    test_samples.cpp
    test_synthetic_kitti.cpp
  DEPS sfvo::dataset)
target_compile_definitions(test_dataset PRIVATE SFVO_DATASET_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
