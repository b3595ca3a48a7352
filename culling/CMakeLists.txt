file(GLOB CULLKIT_CULLING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
cullkit_add_module(NAME culling SOURCES ${CULLKIT_CULLING_SOURCES}
  PUBLIC_DEPS cullkit::spatial cullkit::raster
  PRIVATE_DEPS TBB::tbb meshoptimizer::meshoptimizer)
# AVX2 kernels: dispatched at run time with cpu_has_avx2().
cullkit_enable_avx2(${CMAKE_CURRENT_SOURCE_DIR}/src/frustum_batch_avx2.cpp)
