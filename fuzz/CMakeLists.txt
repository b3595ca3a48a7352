# libFuzzer target for the glTF loader (needs clang; configure with CXX=clang++-14).
# The ctest entry fuzz_gltf_loader runs it for about 60 s, seeded from ../shared/scenes and
# ../shared/bad-gltf (copied into a corpus directory in the build tree at test time).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "CULLKIT_BUILD_FUZZERS needs clang (CXX=clang++-14); fuzzers skipped")
  return()
endif()

enable_testing()
add_executable(fuzz_gltf_loader fuzz_gltf_loader.cpp)
target_link_libraries(fuzz_gltf_loader PRIVATE cullkit::gltf cullkit_build_flags)
target_compile_options(fuzz_gltf_loader PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(fuzz_gltf_loader PRIVATE -fsanitize=fuzzer,address,undefined)
set_target_properties(fuzz_gltf_loader PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

set(CULLKIT_FUZZ_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Shared data used to seed the fuzzer")
set(CULLKIT_FUZZ_SECONDS 60 CACHE STRING "Seconds the fuzz_gltf_loader test runs")
add_test(NAME fuzz_gltf_loader
  COMMAND ${CMAKE_COMMAND}
    -DFUZZER=$<TARGET_FILE:fuzz_gltf_loader>
    -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/corpus
    -DSHARED=${CULLKIT_FUZZ_SHARED_DIR}
    -DSECONDS=${CULLKIT_FUZZ_SECONDS}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
set_tests_properties(fuzz_gltf_loader PROPERTIES TIMEOUT 600)
