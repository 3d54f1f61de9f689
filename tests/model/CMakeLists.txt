sfvo_add_test(test_model
  SOURCES
    test_unimatch_attention.cpp
    test_unimatch_cuda.cpp
    test_unimatch_matcher.cpp
    test_unimatch_parity.cpp
    test_unimatch_sizes.cpp
  DEPS sfvo::unimatch sfvo::checkpoint sfvo::core)
if(TARGET sfvo_match)
  add_test(NAME sfvo_match_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sfvo_match_cli.sh $<TARGET_FILE:sfvo_match>
           ${SFVO_SHARED_DIR}/fixtures/unimatch)
endif()
