# Examples an engine programmer can copy. Each is built in this tree (so a broken example fails
# the build) and, as a test, against the installed package with find_package(cullkit COMPONENTS
# culling) only (public headers, no Embree, tinygltf or stb), then run.
add_executable(cullkit_example_engine_loop engine_loop/main.cpp)
target_link_libraries(cullkit_example_engine_loop PRIVATE cullkit::culling)
if(CULLKIT_BUILD_TESTS)
  add_test(NAME example_engine_loop COMMAND cullkit_example_engine_loop)
  set(example_flags "")
  if(CULLKIT_SANITIZE)
    set(example_flags "-fsanitize=address,undefined")
  endif()
  add_test(NAME example_engine_loop_installed
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${CMAKE_BINARY_DIR}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/engine_loop
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/engine_loop-work
      "-DCONSUMER_FLAGS=${example_flags}"
      -DCONSUMER_EXE=engine_loop
      "-DFORBIDDEN_LIBS=embree|tinygltf|libstb"
      -P ${CMAKE_SOURCE_DIR}/tests/install/run_consumer.cmake)
  set_tests_properties(example_engine_loop_installed PROPERTIES TIMEOUT 600)
endif()
