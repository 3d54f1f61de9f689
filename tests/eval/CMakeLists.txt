sfvo_add_test(test_eval
  SOURCES
    test_evaluation_fixture.cpp
  DEPS sfvo::eval)
