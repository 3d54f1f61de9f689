sfvo_add_library(sfvo_pipeline
  SOURCES
    correspondence_source.cpp
    cuda_graph_network.cpp
    cv_tensor.cpp
    ground_truth_correspondences.cpp
    inference_job.cpp
    classic_correspondences.cpp
    make_correspondence_source.cpp
    odometry.cpp
    model_file.cpp
    network_correspondences.cpp
    run_sequence.cpp
  DEPS sfvo::dataset sfvo::eval sfvo::solver sfvo::norm_operators sfvo::geometry sfvo::core ${OpenCV_LIBS} Eigen3::Eigen)
add_library(sfvo::pipeline ALIAS sfvo_pipeline)
