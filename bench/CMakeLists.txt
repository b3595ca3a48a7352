# One benchmark executable from every bench/*.cpp; scripts/bench.sh runs it and writes JSON.
file(GLOB CULLKIT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT CULLKIT_BENCH_SOURCES)
  return()
endif()
cullkit_add_executable(cullkit_bench SOURCES ${CULLKIT_BENCH_SOURCES}
  LIBS cullkit::cullkit benchmark::benchmark_main nanoflann::nanoflann TBB::tbb)
target_include_directories(cullkit_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
target_compile_definitions(cullkit_bench PRIVATE CULLKIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  CULLKIT_BINARY_DIR="${CMAKE_BINARY_DIR}")
set_target_properties(cullkit_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Peers measured side by side (bench_moc.cpp, docs/peers.md); absent peers skip their benchmarks.
include(CullkitPeers)
if(TARGET cullkit_peer_moc)
  target_link_libraries(cullkit_bench PRIVATE cullkit_peer_moc)
  target_compile_definitions(cullkit_bench PRIVATE CULLKIT_HAVE_MOC=1)
endif()
