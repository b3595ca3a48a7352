# Installs the build tree into a scratch prefix and builds a tiny consumer with find_package(cullkit).
# A sanitized cullkit needs a sanitized consumer link (the static libraries call the runtimes).
set(consumer_flags "")
if(CULLKIT_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work
    "-DCONSUMER_FLAGS=${consumer_flags}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
