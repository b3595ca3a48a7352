# libFuzzer target for the glTF loader (needs clang; configure with CXX=clang++-14).
# The ctest entries fuzz_gltf_loader and fuzz_glb_container run about 30 s each, seeded from
# ../shared/scenes and ../shared/bad-gltf (copied into corpus directories in the build tree).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "CULLKIT_BUILD_FUZZERS needs clang (CXX=clang++-14); fuzzers skipped")
  return()
endif()

enable_testing()
set(CULLKIT_FUZZ_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Shared data used to seed the fuzzers")
set(CULLKIT_FUZZ_SECONDS 60 CACHE STRING "Seconds the fuzz tests run in total (split between the fuzzers)")
math(EXPR fuzz_seconds_each "${CULLKIT_FUZZ_SECONDS} / 2")

# fuzz_gltf_loader: arbitrary bytes (JSON, or GLB when the magic is there);
# fuzz_glb_container: GLB containers, JSON inputs wrapped into fuzzed container layouts.
foreach(fuzzer fuzz_gltf_loader fuzz_glb_container)
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE cullkit::gltf cullkit_build_flags)
  target_compile_options(${fuzzer} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${fuzzer} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_test(NAME ${fuzzer}
    COMMAND ${CMAKE_COMMAND}
      -DFUZZER=$<TARGET_FILE:${fuzzer}>
      -DCORPUS=${CMAKE_CURRENT_BINARY_DIR}/corpus_${fuzzer}
      -DSHARED=${CULLKIT_FUZZ_SHARED_DIR}
      -DSECONDS=${fuzz_seconds_each}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  set_tests_properties(${fuzzer} PROPERTIES TIMEOUT 600)
endforeach()
