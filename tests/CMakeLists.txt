# Test executables: every tests/<module>/test_*.cpp is one executable and one ctest entry
# (fast under the sanitizers), linked with all of cullkit and GoogleTest.
# NEEDS_CLI: the test runs the built `cullkit` program, so it gets CULLKIT_CLI_PATH and builds
# after cullkit_cli; the others do not wait for the CLI (building one test stays small).
function(cullkit_add_test name)
  cmake_parse_arguments(T "NEEDS_CLI" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  cullkit_add_executable(${name} SOURCES ${T_SOURCES} LIBS ${T_LIBS} GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
  target_compile_definitions(${name} PRIVATE CULLKIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CULLKIT_BINARY_DIR="${CMAKE_BINARY_DIR}")
  if(T_NEEDS_CLI AND TARGET cullkit_cli)
    target_compile_definitions(${name} PRIVATE CULLKIT_CLI_PATH="$<TARGET_FILE:cullkit_cli>")
    add_dependencies(${name} cullkit_cli)
  endif()
  add_test(NAME ${name} COMMAND ${name} --gtest_brief=1)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 1200)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
endfunction()

foreach(dir scene spatial raster culling oracle tools)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  foreach(src ${test_sources})
    get_filename_component(stem ${src} NAME_WE)
    if(dir STREQUAL "oracle" OR dir STREQUAL "tools")
      if(NOT CULLKIT_WITH_EMBREE)
        continue()
      endif()
    endif()
    # A test needs the CLI when it names CULLKIT_CLI_PATH or runs it through tools/cli_util.hpp
    # (without the definition such a test does not compile, so a missed one cannot pass silently;
    # re-read when the file changes: CMake reconfigures, well under a second).
    file(READ ${src} test_text)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
    set(needs_cli "")
    if(test_text MATCHES "CULLKIT_CLI_PATH|cli_util\\.hpp")
      set(needs_cli NEEDS_CLI)
    endif()
    cullkit_add_test(${dir}_${stem} ${needs_cli} SOURCES ${src} LIBS cullkit::cullkit)
    if(dir STREQUAL "tools")
      # The CLI tests decode the PNGs the program writes (stb_image, Debian's libstb).
      target_link_libraries(${dir}_${stem} PRIVATE PkgConfig::STB)
      # ... and the animated WebPs (libwebpdemux).
      if(TARGET PkgConfig::WEBP)
        target_link_libraries(${dir}_${stem} PRIVATE PkgConfig::WEBP)
      endif()
    endif()
  endforeach()
endforeach()

# The compressed-stream tests encode their own streams (meshoptimizer's and Draco's encoders).
target_link_libraries(scene_test_gltf_compressed_streams PRIVATE meshoptimizer::meshoptimizer draco::draco)

if(CULLKIT_WITH_EMBREE AND CULLKIT_BUILD_TOOLS)
  add_subdirectory(install)
endif()
