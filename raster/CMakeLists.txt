file(GLOB CULLKIT_RASTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
cullkit_add_module(NAME raster SOURCES ${CULLKIT_RASTER_SOURCES}
  PUBLIC_DEPS cullkit::scene
  PRIVATE_DEPS TBB::tbb)
# stb_image_write is header-only: its implementation is compiled into framebuffer.cpp, so the
# library needs the headers at build time only (nothing stb in the installed package).
target_include_directories(cullkit_raster SYSTEM PRIVATE ${STB_INCLUDE_DIRS})
# Scalar and SIMD depth kernels must round identically: no FMA contraction anywhere in raster.
target_compile_options(cullkit_raster PRIVATE -ffp-contract=off)
foreach(kernel depth_kernel_sse41 occlusion_kernel_sse41 occlusion_span_fill_sse41 masked_span_fill_sse41)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${kernel}.cpp)
    cullkit_enable_sse41(${CMAKE_CURRENT_SOURCE_DIR}/src/${kernel}.cpp)
  endif()
endforeach()
foreach(kernel depth_kernel_avx2 occlusion_kernel_avx2 shaded_kernel_avx2 occlusion_prefilter_avx2
               occlusion_span_fill_avx2 masked_span_fill_avx2)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${kernel}.cpp)
    cullkit_enable_avx2(${CMAKE_CURRENT_SOURCE_DIR}/src/${kernel}.cpp)
  endif()
endforeach()
cullkit_enable_avx512(${CMAKE_CURRENT_SOURCE_DIR}/src/occlusion_kernel_avx512.cpp
                      ${CMAKE_CURRENT_SOURCE_DIR}/src/masked_span_fill_avx512.cpp)
