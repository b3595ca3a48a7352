# Test executables: one ctest entry per executable (fast under the sanitizers), with the shared
# data folder passed through CULLKIT_DATA when it exists.
set(CULLKIT_DEFAULT_DATA ${CMAKE_SOURCE_DIR}/../shared)

# cullkit_add_test(NAME SOURCES a.cpp... LIBS ... [TIMEOUT s])
function(cullkit_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  cullkit_add_executable(${name} SOURCES ${T_SOURCES} LIBS ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
  target_compile_definitions(${name} PRIVATE CULLKIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CULLKIT_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name} --gtest_brief=1)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 900)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()

foreach(dir scene spatial raster culling oracle tools install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
