# The SFVO training experiment: the network, its data and its validation wired into the trainer.
sfvo_add_library(sfvo_experiment
  SOURCES
    sfvo_task.cpp
    confidence_collapse_watch.cpp
    odometry_validator.cpp
    train_experiment.cpp
    checkpoint_on_sequence.cpp
    reduced_ground_truth.cpp
    confidence_study.cpp
    convergence_study.cpp
    correspondence_error_study.cpp
  DEPS sfvo::deploy sfvo::config sfvo::training sfvo::pipeline sfvo::model sfvo::dataset sfvo::eval sfvo::core)
add_library(sfvo::experiment ALIAS sfvo_experiment)
