# Installs the build tree into a scratch prefix and builds tiny consumers with find_package(cullkit):
# install_consumer uses the whole package, install_consumer_culling only COMPONENTS culling (with
# Embree, tinygltf, nlohmann-json and pkg-config disabled, and no Embree/tinygltf/stb library in
# the program's dynamic dependencies).
# A sanitized cullkit needs a sanitized consumer link (the static libraries call the runtimes).
set(consumer_flags "")
if(CULLKIT_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
foreach(consumer consumer consumer_culling)
  if(consumer STREQUAL "consumer")
    set(test_name install_consumer)
    set(forbidden "")
  else()
    set(test_name install_${consumer})
    set(forbidden "embree|tinygltf|libstb")
  endif()
  add_test(NAME ${test_name}
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${CMAKE_BINARY_DIR}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/${consumer}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/${consumer}-work
      "-DCONSUMER_FLAGS=${consumer_flags}"
      "-DFORBIDDEN_LIBS=${forbidden}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 600)
endforeach()
