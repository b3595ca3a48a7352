file(GLOB CULLKIT_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
cullkit_add_executable(cullkit_cli SOURCES ${CULLKIT_TOOL_SOURCES}
  LIBS cullkit::cullkit CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb PkgConfig::STB PkgConfig::WEBP)
set_target_properties(cullkit_cli PROPERTIES OUTPUT_NAME cullkit RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS cullkit_cli RUNTIME DESTINATION bin)
