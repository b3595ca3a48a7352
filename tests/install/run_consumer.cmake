# Script mode: install BUILD_DIR into WORK_DIR/prefix, then configure, build and run the consumer
# in SOURCE_DIR (its program: CONSUMER_EXE, default `consumer`); optionally check its dynamic
# dependencies against FORBIDDEN_LIBS.
if(NOT CONSUMER_EXE)
  set(CONSUMER_EXE consumer)
endif()
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
  RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
  "-DCMAKE_CXX_FLAGS=${CONSUMER_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_FLAGS}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer configure failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer build failed (${rc})")
endif()
execute_process(COMMAND ${WORK_DIR}/build/${CONSUMER_EXE} RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "consumer: ${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "consumer failed (${rc})")
endif()
# FORBIDDEN_LIBS: a regex no dynamic dependency of the consumer may match (ldd).
if(FORBIDDEN_LIBS)
  execute_process(COMMAND ldd ${WORK_DIR}/build/${CONSUMER_EXE} RESULT_VARIABLE rc OUTPUT_VARIABLE deps)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "ldd failed (${rc})")
  endif()
  string(REGEX MATCH "[^\n]*(${FORBIDDEN_LIBS})[^\n]*" bad "${deps}")
  if(bad)
    message(FATAL_ERROR "the consumer depends on a library it must not need: ${bad}")
  endif()
  message(STATUS "consumer dynamic dependencies:\n${deps}")
endif()
