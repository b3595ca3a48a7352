# Helpers shared by every module: warnings as errors on our code, sanitizers, SIMD flags.

# Flags for our own targets only (dependencies are consumed as SYSTEM includes).
add_library(cullkit_build_flags INTERFACE)
target_compile_options(cullkit_build_flags INTERFACE
  $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic -Werror>)
if(CULLKIT_SANITIZE)
  # -O1 (after the build type's -O3, so it wins): the level AddressSanitizer recommends; it builds
  # the tree in about half the time of -O3 with sanitizers, which was most of the suite's time.
  target_compile_options(cullkit_build_flags INTERFACE
    $<BUILD_INTERFACE:-O1 -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer>)
  target_link_options(cullkit_build_flags INTERFACE
    $<BUILD_INTERFACE:-fsanitize=address,undefined -fno-sanitize-recover=all>)
  target_compile_definitions(cullkit_build_flags INTERFACE $<BUILD_INTERFACE:CULLKIT_SANITIZED=1>)
endif()

# Exported targets are collected in a global property and installed by CullkitInstall.cmake.
define_property(GLOBAL PROPERTY CULLKIT_EXPORTED_TARGETS BRIEF_DOCS "cullkit libraries" FULL_DOCS "installed")

# cullkit_add_module(NAME scene SOURCES a.cpp ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Creates static library cullkit_<NAME>, alias cullkit::<NAME>, headers in <NAME>/include.
function(cullkit_add_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target cullkit_${M_NAME})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(cullkit::${M_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME} OUTPUT_NAME cullkit_${M_NAME})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS} $<BUILD_INTERFACE:cullkit_build_flags>)
  set_property(GLOBAL APPEND PROPERTY CULLKIT_EXPORTED_TARGETS ${target})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION include)
endfunction()

# cullkit_enable_avx2(file.cpp ...): compile these files with AVX2+FMA; callers must dispatch at
# run time (cullkit::cpu_has_avx2()) so the default build still runs on any x86-64 machine.
function(cullkit_enable_avx2)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mlzcnt")
endfunction()

# cullkit_enable_avx512(file.cpp ...): AVX-512F kernels (dispatched at run time with
# cullkit::cpu_has_avx512(), like AVX2).
function(cullkit_enable_avx512)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma")
endfunction()

# cullkit_enable_sse41(file.cpp ...): SSE4.1 baseline kernels (dispatched like AVX2).
function(cullkit_enable_sse41)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-msse4.1")
endfunction()

# cullkit_add_executable(NAME src... [LIBS ...]): an executable of ours with our warning flags.
function(cullkit_add_executable name)
  cmake_parse_arguments(E "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${E_SOURCES})
  target_link_libraries(${name} PRIVATE ${E_LIBS} cullkit_build_flags)
endfunction()
