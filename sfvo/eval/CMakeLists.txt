# The library target is sfvo_evaluation (alias sfvo::eval): "sfvo_eval" is the program's name.
sfvo_add_library(sfvo_evaluation
  SOURCES
    trajectory.cpp
    trajectory_io.cpp
    association.cpp
    umeyama.cpp
    rotation_angle.cpp
    statistics.cpp
    ate.cpp
    rpe.cpp
    translation_scale.cpp
    axis_errors.cpp
    kitti_metrics.cpp
    evaluation.cpp
    report.cpp
    plot.cpp
    line_chart.cpp
  DEPS sfvo::core Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS})
add_library(sfvo::eval ALIAS sfvo_evaluation)
