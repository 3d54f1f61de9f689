sfvo_add_test(test_experiment
  SOURCES
    test_train_experiment.cpp
    test_confidence_collapse_watch.cpp
    test_odometry_validator.cpp
    test_eighth_targets.cpp
    test_confidence_study.cpp
    test_convergence_study.cpp
    test_correspondence_error_study.cpp
    ../dataset/synth_fixture.cpp
    ../model/sfvo_test_scene.cpp
  DEPS sfvo::experiment sfvo::config sfvo::dataset sfvo::model nlohmann_json::nlohmann_json)
if(TARGET sfvo_train AND TARGET sfvo_synth AND TARGET sfvo_export AND TARGET sfvo_strip_checkpoint)
  add_test(NAME sfvo_train_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sfvo_train_cli.sh $<TARGET_FILE:sfvo_train>
           $<TARGET_FILE:sfvo_synth> ${PROJECT_SOURCE_DIR}/configs $<TARGET_FILE:sfvo_export> $<TARGET_FILE:sfvo_infer>
           $<TARGET_FILE:sfvo_strip_checkpoint>)
  set_tests_properties(sfvo_train_cli PROPERTIES
    ENVIRONMENT "SFVO_LAUNCHER=${PROJECT_SOURCE_DIR}/tools/launch_distributed.sh")
  # The script finds both programs where this build puts them: BUILD/train, BUILD/tools.
  add_test(NAME render_training_data_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_training_data_cli.sh
           ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  add_test(NAME carried_build_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/carried_build_cli.sh
           ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
endif()
target_compile_definitions(test_experiment PRIVATE SFVO_SHIPPED_MODEL="${PROJECT_SOURCE_DIR}/models/sfvo_synthetic_small.pt")
