set(_model_tests
  test_norm_operators.cpp
  test_unimatch_attention.cpp
  test_unimatch_cuda.cpp
  test_unimatch_instance_norm.cpp
  test_unimatch_layer_norm.cpp
  test_unimatch_parity.cpp
  test_unimatch_sizes.cpp
  test_sfvo_network.cpp
  test_sfvo_objective.cpp
  sfvo_test_scene.cpp)
set(_model_deps sfvo::model sfvo::unimatch sfvo::checkpoint sfvo::core)
if(NOT SFVO_WITHOUT_OPENCV)
  list(APPEND _model_tests test_unimatch_matcher.cpp)
  list(APPEND _model_deps sfvo::unimatch_io)
endif()
sfvo_add_test(test_model SOURCES ${_model_tests} DEPS ${_model_deps})
if(TARGET sfvo_match)
  add_test(NAME sfvo_match_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sfvo_match_cli.sh $<TARGET_FILE:sfvo_match>
           ${SFVO_SHARED_DIR}/fixtures/unimatch)
endif()
