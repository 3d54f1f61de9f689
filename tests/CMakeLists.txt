find_package(Catch2 2 REQUIRED)
include(Catch)

# Shared test main and helpers; the fixtures folder is ../shared beside the checkout.
get_filename_component(_sfvo_default_shared "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
set(SFVO_SHARED_DIR "${_sfvo_default_shared}" CACHE PATH "The shared fixtures folder")
sfvo_add_library(sfvo_test_main SOURCES main.cpp support.cpp DEPS Catch2::Catch2 sfvo::core)
target_compile_definitions(sfvo_test_main PUBLIC SFVO_SHARED_DIR="${SFVO_SHARED_DIR}")
# Catch2's runner is compiled where CATCH_CONFIG_RUNNER is defined before its header: never batched.
set_source_files_properties(main.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# sfvo_add_test(NAME sources... DEPS targets...): one Catch2 executable per module. On a LibTorch
# without CUDA the [cuda] cases are not registered with CTest at all; on a CUDA build they are,
# and skip themselves at run time when no GPU is visible.
function(sfvo_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  sfvo_add_executable(${name} SOURCES ${ARG_SOURCES} DEPS sfvo_test_main ${ARG_DEPS})
  if(SFVO_TORCH_HAS_CUDA)
    catch_discover_tests(${name} PROPERTIES TIMEOUT 1200)
  else()
    catch_discover_tests(${name} TEST_SPEC "~[cuda]" PROPERTIES TIMEOUT 1200)
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(checkpoint)
add_subdirectory(model)
add_subdirectory(loss)
add_subdirectory(bench)
if(NOT SFVO_WITHOUT_OPENCV)
  add_subdirectory(dataset)
  add_subdirectory(eval)
  add_subdirectory(config)
  add_subdirectory(training)
  add_subdirectory(pipeline)
  add_subdirectory(experiment)
  add_subdirectory(deploy)
  set(_sfvo_programs sfvo_bench sfvo_check_data sfvo_confidence_maps sfvo_convergence sfvo_correspondence_error sfvo_eval sfvo_export
      sfvo_infer sfvo_match sfvo_pnp_demo sfvo_strip_checkpoint sfvo_synth sfvo_train)
  set(_sfvo_program_files)
  foreach(_program IN LISTS _sfvo_programs)
    list(APPEND _sfvo_program_files "$<TARGET_FILE:${_program}>")
  endforeach()
  add_test(NAME programs_answer_help COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/programs_help.sh ${_sfvo_program_files})
endif()
