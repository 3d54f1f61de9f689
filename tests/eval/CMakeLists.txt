sfvo_add_test(test_eval
  SOURCES
    test_trajectory_io.cpp
    test_association.cpp
    test_umeyama.cpp
    test_rotation_angle.cpp
    test_statistics.cpp
    test_axis_errors.cpp
    test_translation_scale.cpp
    test_kitti_metrics.cpp
    test_report.cpp
    test_evaluation_fixture.cpp
    test_evaluation_mixed.cpp
    test_sfvo_eval_binary.cpp
  DEPS sfvo::eval)
# The program's own test runs it through the shell; without the tools it has nothing to run.
if(TARGET sfvo_eval)
  target_compile_definitions(test_eval PRIVATE SFVO_EVAL_BINARY="$<TARGET_FILE:sfvo_eval>")
  add_dependencies(test_eval sfvo_eval)
else()
  target_compile_definitions(test_eval PRIVATE SFVO_EVAL_BINARY="")
endif()
if(EXISTS /usr/bin/python3)
  add_test(NAME results_table_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/results_table_cli.sh /usr/bin/python3
           ${PROJECT_SOURCE_DIR}/tools/results/results_table.py)
  add_test(NAME train_log_medians_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train_log_medians_cli.sh /usr/bin/python3
           ${PROJECT_SOURCE_DIR}/tools/results/train_log_medians.py)
  add_test(NAME correspondence_table_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/correspondence_table_cli.sh
           /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/results/correspondence_table.py)
  if(TARGET sfvo_infer AND TARGET sfvo_synth AND TARGET sfvo_eval)
    # The script finds the programs where this build puts them: BUILD/infer, BUILD/tools.
    add_test(NAME evaluate_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_cli.sh ${PROJECT_SOURCE_DIR}
             ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}/models/sfvo_synthetic_small.pt)
  endif()
endif()
