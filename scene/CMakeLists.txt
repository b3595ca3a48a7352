file(GLOB CULLKIT_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
cullkit_add_module(NAME scene SOURCES ${CULLKIT_SCENE_SOURCES}
  PUBLIC_DEPS glm::glm
  PRIVATE_DEPS TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json TBB::tbb)
