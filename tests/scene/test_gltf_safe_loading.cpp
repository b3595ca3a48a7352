// Safe loading (docs/gltf.md, "Safe loading"): hostile files generated at test time into a
// scratch folder. URIs stay inside the scene's folder (after percent-decoding, no absolute paths,
// no symlink escape) unless allow_outside_uris; images outside are never opened and the warning
// does not tell whether they exist; declared sizes are charged against the memory budget before
// anything is allocated (the charged bytes stay within 10x the file); world transforms and
// bounds are finite after the graph update.
#include "gltf_test_builder.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using cullkit::test::GltfBuilder;
using nlohmann::json;

/// A scratch folder: ROOT/outside.bin, ROOT/secret.png next to ROOT/scene/ (the scene's folder).
struct Sandbox {
  fs::path root;
  fs::path scene;
  Sandbox() {
    std::random_device rd;
    root = fs::temp_directory_path() / ("cullkit-safe-" + std::to_string(rd()) + std::to_string(rd()));
    scene = root / "scene";
    fs::create_directories(scene);
  }
  ~Sandbox() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  Sandbox(const Sandbox&) = delete;
  Sandbox& operator=(const Sandbox&) = delete;
  static void write(const fs::path& p, const void* data, std::size_t size) {
    std::ofstream out(p, std::ios::binary);
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  static void write(const fs::path& p, const std::string& text) { write(p, text.data(), text.size()); }
};

/// One triangle whose buffer lives in an external file named by `uri` (bytes written to `bin`).
std::string triangle_with_buffer_uri(const std::string& uri, const fs::path& bin) {
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_mesh(pos, -1);
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  Sandbox::write(bin, b.bin.data(), b.bin.size());
  json j = b.doc;
  j["buffers"] = json::array({{{"byteLength", b.bin.size()}, {"uri", uri}}});
  return j.dump();
}

/// Loads `text` written as scene/NAME; returns the LoadError's message ("" when it loaded).
std::string load_error(const Sandbox& box, const std::string& text,
                       const cullkit::GltfLoadOptions& options = {}, const std::string& name = "x.gltf") {
  const fs::path file = box.scene / name;
  Sandbox::write(file, text);
  try {
    (void)cullkit::load_gltf(file, options);
  } catch (const cullkit::LoadError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
    EXPECT_EQ(e.file(), file.string());
    return e.what();
  }
  return "";
}

TEST(GltfSafeLoading, BufferUrisThatLeaveTheFolderAreRefused) {
  Sandbox box;
  const fs::path outside = box.root / "outside.bin";
  const std::vector<std::string> escapes = {"../outside.bin",
                                            "..%2Foutside.bin",
                                            "%2E%2E/outside.bin",
                                            "sub/../../outside.bin",
                                            "../../../../../../../../../../etc/passwd",
                                            outside.string(),
                                            "/etc/passwd"};
  for (const std::string& uri : escapes) {
    const std::string text = triangle_with_buffer_uri(uri, outside);
    const std::string err = load_error(box, text);
    EXPECT_NE(err.find("buffers[0].uri"), std::string::npos) << uri << ": " << err;
    EXPECT_TRUE(err.find("leaves the scene's folder") != std::string::npos ||
                err.find("absolute path") != std::string::npos)
        << uri << ": " << err;
  }
  // The opt-in for trusted files reads it (the bytes are the triangle's vertices).
  cullkit::GltfLoadOptions trusted;
  trusted.allow_outside_uris = true;
  for (const std::string& uri :
       {std::string("../outside.bin"), std::string("..%2Foutside.bin"), outside.string()}) {
    Sandbox::write(box.scene / "t.gltf", triangle_with_buffer_uri(uri, outside));
    const cullkit::Scene s = cullkit::load_gltf(box.scene / "t.gltf", trusted);
    ASSERT_EQ(s.meshes.size(), 1u) << uri;
    EXPECT_EQ(s.meshes[0].primitives[0].positions[1], glm::vec3(1, 0, 0)) << uri;
  }
  // Inside the folder (also through a subfolder and back) is fine.
  fs::create_directories(box.scene / "sub");
  const std::string inside = triangle_with_buffer_uri("sub/../in.bin", box.scene / "in.bin");
  EXPECT_EQ(load_error(box, inside), "");
}

TEST(GltfSafeLoading, SymlinksLeadingOutAreRefused) {
  Sandbox box;
  const std::string text = triangle_with_buffer_uri("link.bin", box.root / "outside.bin");
  fs::create_symlink(box.root / "outside.bin", box.scene / "link.bin");
  const std::string err = load_error(box, text);
  EXPECT_NE(err.find("buffers[0].uri"), std::string::npos) << err;
  EXPECT_NE(err.find("leaves the scene's folder"), std::string::npos) << err;
  fs::create_directory_symlink(box.root, box.scene / "up");
  EXPECT_NE(
      load_error(box, triangle_with_buffer_uri("up/outside.bin", box.root / "outside.bin")).find("leaves"),
      std::string::npos);
  // A symlink that stays inside the folder is followed.
  const std::string ok = triangle_with_buffer_uri("inner_link.bin", box.scene / "real.bin");
  fs::create_symlink(box.scene / "real.bin", box.scene / "inner_link.bin");
  EXPECT_EQ(load_error(box, ok), "");
}

TEST(GltfSafeLoading, ImagesOutsideAreNotOpenedAndDoNotRevealExistence) {
  Sandbox box;
  Sandbox::write(box.root / "secret.png", std::string("\x89PNG\r\n\x1a\n", 8));
  const auto load_with_image = [&](const std::string& uri) {
    GltfBuilder b;
    const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
    b.add_mesh(pos, -1);
    b.add_node({{"mesh", 0}});
    b.set_scene({0});
    b.doc["images"] = {{{"uri", uri}}};
    b.doc["textures"] = {{{"source", 0}}};
    Sandbox::write(box.scene / "img.gltf", b.gltf());
    return cullkit::load_gltf(box.scene / "img.gltf");
  };
  const cullkit::Scene existing = load_with_image("../secret.png");
  const cullkit::Scene missing = load_with_image("../no_such_file.png");
  const cullkit::Scene absolute = load_with_image((box.root / "secret.png").string());
  for (const cullkit::Scene* s : {&existing, &missing, &absolute}) {
    EXPECT_EQ(s->meshes[0].triangle_count(), 1u);  // geometry loads
    ASSERT_EQ(s->warnings.size(), 1u);
    EXPECT_NE(s->warnings[0].find("images[0].uri"), std::string::npos) << s->warnings[0];
    EXPECT_NE(s->warnings[0].find("not opened"), std::string::npos) << s->warnings[0];
  }
  // Existing or not: the same words.
  EXPECT_EQ(existing.warnings, missing.warnings);
  // Inside the folder a missing image is reported as missing (that reveals nothing outside).
  const cullkit::Scene inside = load_with_image("nothing_here.png");
  ASSERT_EQ(inside.warnings.size(), 1u);
  EXPECT_NE(inside.warnings[0].find("not found"), std::string::npos) << inside.warnings[0];
}

/// Runs a load that must be refused by the memory budget: one line naming `path_part` and the
/// budget, in under 2 s, with no more charged than the budget (10x the file + 64 MiB) and, for a
/// `tiny` file refused at its first large request, no more than 10x the file.
void expect_budget_refusal(const Sandbox& box, const std::string& text, const std::string& path_part,
                           bool tiny, cullkit::GltfLoadOptions options = {}) {
  std::uint64_t charged = 0;
  options.charged_bytes = &charged;
  const auto start = std::chrono::steady_clock::now();
  const std::string err = load_error(box, text, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(err.find(path_part), std::string::npos) << err;
  EXPECT_NE(err.find("memory budget"), std::string::npos) << err;
  EXPECT_LT(seconds, 2.0);
  EXPECT_LE(charged, 10 * text.size() + (64u << 20)) << err;
  if (tiny) {
    EXPECT_LE(charged, 10 * text.size()) << err;
  }
}

TEST(GltfSafeLoading, DeclaredCountsAreChargedBeforeAllocating) {
  Sandbox box;
  // 256 bytes of JSON: a POSITION accessor without bufferView (zeros by spec) of 267M vertices.
  const std::string huge_positions =
      R"({"asset":{"version":"2.0"},"accessors":[{"componentType":5126,"count":267000000,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[0,0,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
      R"("nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})";
  ASSERT_LT(huge_positions.size(), 300u);
  expect_budget_refusal(box, huge_positions, "meshes[0].primitives[0].attributes.POSITION", true);

  // EXT_mesh_gpu_instancing with 16M instances declared in a few hundred bytes.
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_mesh(pos, -1);
  b.doc["accessors"].push_back({{"componentType", 5126}, {"count", 16000000}, {"type", "VEC3"}});
  b.add_node(
      {{"mesh", 0}, {"extensions", {{"EXT_mesh_gpu_instancing", {{"attributes", {{"TRANSLATION", 1}}}}}}}});
  b.set_scene({0});
  b.doc["extensionsUsed"] = {"EXT_mesh_gpu_instancing"};
  expect_budget_refusal(box, b.gltf(), "nodes[0].extensions.EXT_mesh_gpu_instancing", true);

  // One mesh instanced on many nodes: the instanced triangles are charged, not only the nodes.
  GltfBuilder wide;
  std::vector<float> strip;
  for (int i = 0; i < 30000; ++i) {
    strip.insert(strip.end(), {static_cast<float>(i / 2), static_cast<float>(i % 2), 0.0f});
  }
  const int strip_pos = wide.add_positions(strip);
  wide.add_mesh(strip_pos, -1, 5);  // a 29,998-triangle strip
  std::vector<int> roots;
  for (int i = 0; i < 3000; ++i) roots.push_back(wide.add_node({{"mesh", 0}}));
  wide.set_scene(roots);
  const std::string wide_text = wide.gltf();  // ~440 KB file, 90M instanced triangles
  expect_budget_refusal(box, wide_text, "nodes[", false);

  // Opting in lifts the budget (the loader's other limits still hold).
  cullkit::GltfLoadOptions trusted;
  trusted.unlimited_memory = true;
  Sandbox::write(box.scene / "wide.gltf", wide_text);
  EXPECT_EQ(cullkit::load_gltf(box.scene / "wide.gltf", trusted).graph.size(), 3000u);
}

TEST(GltfSafeLoading, DataUrisAreChargedBeforeTinygltfDecodesThem) {
  Sandbox box;
  GltfBuilder b;
  std::vector<float> xyz(3 * 700000, 0.0f);  // 8.4 MB of vertices: an 11 MB data: URI
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = static_cast<float>(i % 97);
  const int pos = b.add_positions(xyz);
  b.add_mesh(pos, -1);
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  const std::string text = b.gltf();
  // The explicit cap refuses it before any JSON parser or base64 decoder runs.
  cullkit::GltfLoadOptions capped;
  capped.max_memory_bytes = 16u << 20;
  std::uint64_t charged = 0;
  capped.charged_bytes = &charged;
  const auto start = std::chrono::steady_clock::now();
  const std::string err = load_error(box, text, capped);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_NE(err.find("parsing the JSON"), std::string::npos) << err;
  EXPECT_NE(err.find("max_memory_bytes"), std::string::npos) << err;
  EXPECT_EQ(charged, text.size());  // only the file's own bytes were read
  // Under the default budget the same file loads, its data charged within 10x the file.
  cullkit::GltfLoadOptions plain;
  plain.charged_bytes = &charged;
  Sandbox::write(box.scene / "big.gltf", text);
  EXPECT_EQ(cullkit::load_gltf(box.scene / "big.gltf", plain).meshes[0].primitives[0].positions.size(),
            700000u);
  EXPECT_LE(charged, 10 * text.size());
}

TEST(GltfSafeLoading, WorldTransformsAndBoundsMustBeFinite) {
  Sandbox box;
  // Two nested nodes of scale 1e20: each is finite, their product is not.
  GltfBuilder b;
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_mesh(pos, -1);
  b.add_node({{"children", {1}}, {"scale", {1e20, 1e20, 1e20}}});
  b.add_node({{"mesh", 0}, {"scale", {1e20, 1e20, 1e20}}});
  b.set_scene({0});
  std::string err = load_error(box, b.gltf());
  EXPECT_NE(err.find("nodes[1]: the world transform is not finite"), std::string::npos) << err;

  // A 200-level chain of scale 2 overflows float at depth 128.
  GltfBuilder chain;
  const int cpos = chain.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  chain.add_mesh(cpos, -1);
  for (int i = 0; i < 200; ++i) {
    json node{{"scale", {2, 2, 2}}};
    if (i + 1 < 200) node["children"] = {i + 1};
    if (i == 199) node["mesh"] = 0;
    chain.add_node(node);
  }
  chain.set_scene({0});
  err = load_error(box, chain.gltf());
  EXPECT_NE(err.find("nodes[12"), std::string::npos) << err;  // nodes[127] or nodes[128]
  EXPECT_NE(err.find("not finite"), std::string::npos) << err;

  // Large but finite is fine: bounds stay finite.
  b.doc["nodes"][0]["scale"] = {1e15, 1e15, 1e15};
  b.doc["nodes"][1]["scale"] = {1e15, 1e15, 1e15};
  EXPECT_EQ(load_error(box, b.gltf()), "");
}

}  // namespace
