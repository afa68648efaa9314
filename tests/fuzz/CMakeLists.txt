# libFuzzer targets (docs/reliability.md, scripts/test-fuzz.sh). Only with -DJR_BUILD_FUZZ=ON in a
# clang build dir (build-fuzz/): the script configures it with clang-14, ASan + UBSan
# (JR_SANITIZE=address) and -fsanitize=fuzzer-no-link on every module, so the parsers are
# coverage-instrumented; each target links only the modules its parser lives in.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "JR_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

# The pipeline config reader without the pipeline itself (config.cpp + options.cpp only).
add_library(jr_fuzz_pipeline_config STATIC ${CMAKE_SOURCE_DIR}/src/pipeline/config.cpp
                                           ${CMAKE_SOURCE_DIR}/src/pipeline/options.cpp)
target_include_directories(jr_fuzz_pipeline_config PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR})
target_link_libraries(jr_fuzz_pipeline_config PUBLIC jr_io jr_frontend jr_registration jr_mapping)

# The batch manifest loader without the runner.
add_library(jr_fuzz_manifest STATIC ${CMAKE_SOURCE_DIR}/eval/batch/manifest.cpp)
target_include_directories(jr_fuzz_manifest PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR})
target_link_libraries(jr_fuzz_manifest PUBLIC jr_io)

function(jr_add_fuzzer name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE JR_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  list(APPEND JR_FUZZERS fuzz_${name})
  set(JR_FUZZERS ${JR_FUZZERS} PARENT_SCOPE)
endfunction()
jr_add_fuzzer(scene jr_scene)
jr_add_fuzzer(config jr_fuzz_pipeline_config)
jr_add_fuzzer(tum jr_io)
jr_add_fuzzer(sequence jr_io)
jr_add_fuzzer(manifest jr_fuzz_manifest)
add_custom_target(fuzzers DEPENDS ${JR_FUZZERS})
