# Two libraries from one source tree: cullkit::scene (bounds, meshes, the scene graph,
# generators; needs only GLM) and cullkit::gltf (the glTF loader and open_scene(); tinygltf,
# nlohmann-json, TBB, meshoptimizer and draco for compressed geometry). Every src/gltf_*.cpp
# belongs to cullkit::gltf, so an engine that culls without loading glTF never needs tinygltf.
file(GLOB CULLKIT_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB CULLKIT_GLTF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gltf_*.cpp)
list(REMOVE_ITEM CULLKIT_SCENE_SOURCES ${CULLKIT_GLTF_SOURCES})
cullkit_add_module(NAME scene SOURCES ${CULLKIT_SCENE_SOURCES}
  PUBLIC_DEPS glm::glm)
cullkit_add_module(NAME gltf SOURCES ${CULLKIT_GLTF_SOURCES}
  PUBLIC_DEPS cullkit::scene
  PRIVATE_DEPS TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json TBB::tbb meshoptimizer::meshoptimizer
    draco::draco stb)
