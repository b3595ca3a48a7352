file(GLOB CULLKIT_ORACLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
cullkit_add_module(NAME oracle SOURCES ${CULLKIT_ORACLE_SOURCES}
  PUBLIC_DEPS cullkit::scene cullkit::raster cullkit::culling
  PRIVATE_DEPS embree TBB::tbb)
