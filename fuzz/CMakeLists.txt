# libFuzzer targets (clang only): cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
#   -DSFVO_BUILD_FUZZERS=ON -DSFVO_BUILD_TESTS=OFF -DSFVO_BUILD_TOOLS=OFF; see docs/unimatch.md.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SFVO_BUILD_FUZZERS needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}")
endif()
# The reader's sources are compiled into the target so that they carry the coverage and ASan
# instrumentation; LibTorch itself stays uninstrumented.
add_executable(fuzz_checkpoint_pickle
  fuzz_checkpoint_pickle.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/checkpoint/pickle.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/checkpoint/tensor_records.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/core/error.cpp)
target_link_libraries(fuzz_checkpoint_pickle PRIVATE sfvo_options sfvo_torch)
target_compile_options(fuzz_checkpoint_pickle PRIVATE -fsanitize=fuzzer,address -g -O1)
target_link_options(fuzz_checkpoint_pickle PRIVATE -fsanitize=fuzzer,address)

add_executable(fuzz_checkpoint_archive
  fuzz_checkpoint_archive.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/checkpoint/pickle.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/checkpoint/state_dict.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/checkpoint/tensor_records.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/core/atomic_file.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/core/error.cpp
  ${PROJECT_SOURCE_DIR}/sfvo/core/zip_checksums.cpp)
target_link_libraries(fuzz_checkpoint_archive PRIVATE sfvo_options sfvo_torch)
target_compile_options(fuzz_checkpoint_archive PRIVATE -fsanitize=fuzzer,address -g -O1)
target_link_options(fuzz_checkpoint_archive PRIVATE -fsanitize=fuzzer,address)

# The readers of user files live in whole libraries; those libraries are instrumented in this build
# tree (it is configured for the fuzzers only), the model and LibTorch are not. They compile
# without the shared precompiled header, which clang refuses under other sanitizer flags.
foreach(parsers sfvo_core sfvo_dataset sfvo_evaluation sfvo_config sfvo_training)
  target_compile_options(${parsers} PRIVATE -fsanitize=fuzzer-no-link,address -g)
  set_target_properties(${parsers} PROPERTIES DISABLE_PRECOMPILE_HEADERS ON)
endforeach()
foreach(target fuzz_npy fuzz_zip_checksums fuzz_text_inputs fuzz_evaluation)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address -g -O1)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address)
endforeach()
target_link_libraries(fuzz_npy PRIVATE sfvo::core)
target_link_libraries(fuzz_zip_checksums PRIVATE sfvo::core)
target_link_libraries(fuzz_text_inputs PRIVATE sfvo::config sfvo::dataset sfvo::eval sfvo::training)
target_link_libraries(fuzz_evaluation PRIVATE sfvo::eval)
