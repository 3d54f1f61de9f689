sfvo_add_test(test_deploy
  SOURCES
    test_export.cpp
    test_shipped_model.cpp
    ../model/sfvo_test_scene.cpp
  DEPS sfvo::deploy sfvo::pipeline sfvo::dataset sfvo::training sfvo::loss sfvo::model sfvo::core)
target_compile_definitions(test_deploy PRIVATE SFVO_SHIPPED_MODEL="${PROJECT_SOURCE_DIR}/models/sfvo_synthetic_small.pt"
                           SFVO_EXPORT_BEFORE_FRAME="${CMAKE_CURRENT_SOURCE_DIR}/data/export_before_frame.pt")
# The Python side of the export check uses Debian's python3-torch (the system interpreter: a
# pyenv or venv python3 earlier on PATH usually has no torch).
find_program(SFVO_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(SFVO_SYSTEM_PYTHON)
  execute_process(COMMAND ${SFVO_SYSTEM_PYTHON} -c "import torch, numpy" RESULT_VARIABLE _py_torch OUTPUT_QUIET ERROR_QUIET)
endif()
if(SFVO_SYSTEM_PYTHON AND _py_torch EQUAL 0)
  target_compile_definitions(test_deploy PRIVATE SFVO_PYTHON_TORCH="${SFVO_SYSTEM_PYTHON}"
                             SFVO_RUN_EXPORTED_PY="${CMAKE_CURRENT_SOURCE_DIR}/run_exported.py")
else()
  message(WARNING "tests/deploy: no /usr/bin/python3 with torch (apt-get install python3-torch): "
                  "the Python half of the export check is skipped")
endif()
