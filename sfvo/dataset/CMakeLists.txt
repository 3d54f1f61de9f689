
sfvo_add_library(sfvo_dataset
  SOURCES
    gt_codecs.cpp
    image_io.cpp
    euroc.cpp
    ground_truth.cpp
    kitti.cpp
    loader.cpp
    data_options.cpp
    open_sequence.cpp
    prefetching_sequence.cpp
    rectification.cpp
    rig.cpp
    samples.cpp
    sequence_check.cpp
    stereo_alignment.cpp
    text_parsing.cpp
    synthetic/texture.cpp
    synthetic/scene.cpp
    synthetic/trajectory.cpp
    synthetic/renderer.cpp
    synthetic/kitti_writer.cpp
    synthetic/euroc_writer.cpp
    synthetic/sequence_setup.cpp
    synthetic/synth_options.cpp
  DEPS sfvo::geometry sfvo::core ${OpenCV_LIBS} Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(sfvo_dataset PRIVATE SFVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_library(sfvo::dataset ALIAS sfvo_dataset)
