cmake_minimum_required(VERSION 3.25)
project(cullkit VERSION 0.1.0 LANGUAGES C CXX)

# Options (see README "Build options").
option(CULLKIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CULLKIT_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(CULLKIT_BUILD_TOOLS "Build the cullkit command-line program" ON)
option(CULLKIT_WITH_EMBREE "Build the Embree oracle (cullkit::oracle)" ON)
option(CULLKIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CULLKIT_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CullkitDependencies)
include(CullkitTargets)

if(CULLKIT_BUILD_FUZZERS AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # Coverage feedback and sanitizers in our libraries for the fuzzers (fuzz/); everything else in
  # such a build links the sanitizer runtimes too.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(scene)
add_subdirectory(spatial)
add_subdirectory(raster)
add_subdirectory(culling)
if(CULLKIT_WITH_EMBREE)
  add_subdirectory(oracle)
endif()

# Umbrella target: everything an engine links with one name.
add_library(cullkit_all INTERFACE)
set_target_properties(cullkit_all PROPERTIES EXPORT_NAME cullkit)
target_link_libraries(cullkit_all INTERFACE cullkit_scene cullkit_gltf cullkit_spatial cullkit_raster cullkit_culling)
if(CULLKIT_WITH_EMBREE)
  target_link_libraries(cullkit_all INTERFACE cullkit_oracle)
endif()
add_library(cullkit::cullkit ALIAS cullkit_all)
set_property(GLOBAL APPEND PROPERTY CULLKIT_EXPORTED_TARGETS cullkit_all)

if(CULLKIT_BUILD_TOOLS AND CULLKIT_WITH_EMBREE)
  add_subdirectory(tools)
endif()
if(CULLKIT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(CULLKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(examples)
if(CULLKIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(CullkitInstall)
