sfvo_add_test(test_dataset
  SOURCES
    synth_fixture.cpp
    test_gt_codecs.cpp
    test_prefetching_sequence.cpp
    test_euroc.cpp
    test_kitti.cpp
    test_renderer.cpp
    test_texture_variants.cpp
    test_rig.cpp
    test_samples.cpp
    test_sequence_check.cpp
    test_stereo_alignment.cpp
    test_synthetic_euroc.cpp
    test_synthetic_kitti.cpp
  DEPS sfvo::dataset)
target_compile_definitions(test_dataset PRIVATE SFVO_DATASET_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_definitions(test_dataset PRIVATE SFVO_RIG_EXAMPLE="${PROJECT_SOURCE_DIR}/data/rig_example.json")
if(TARGET sfvo_check_data AND TARGET sfvo_synth)
  add_test(NAME sfvo_check_data_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sfvo_check_data_cli.sh
           $<TARGET_FILE:sfvo_check_data> $<TARGET_FILE:sfvo_synth>)
endif()
