// data: URIs as RFC 2397 writes them (issue 16 item 2): a buffer given in any spelling the RFC
// allows decodes to the same vertices as the canonical base64 form; media types glTF forbids for
// buffers and malformed URIs are refused at the buffer's uri; images take any media type with a
// warning and are never decoded.
#include "gltf_test_builder.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

using cullkit::test::GltfBuilder;
using nlohmann::json;

/// A one-triangle scene with its buffer as a base64 data: URI.
json triangle(GltfBuilder& b) {
  const int pos = b.add_positions({0, 0, 0, 1, 0, 0, 0, 1, 0});
  b.add_mesh(pos, -1);
  b.add_node({{"mesh", 0}});
  b.set_scene({0});
  return json::parse(b.gltf());
}

std::string percent_encoded(const std::vector<unsigned char>& bytes) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : bytes) {
    out += '%';
    out += hex[c >> 4];
    out += hex[c & 15];
  }
  return out;
}

cullkit::Scene load(const json& doc) {
  const std::string text = doc.dump();
  return cullkit::load_gltf_from_memory(text.data(), text.size(), "", "uri.gltf");
}

std::string error_path(const json& doc) {
  try {
    (void)load(doc);
  } catch (const cullkit::LoadError& e) {
    return e.json_path();
  }
  return "(loaded)";
}

TEST(GltfDataUri, EverySpellingOfABufferDecodesTheSameBytes) {
  GltfBuilder b;
  json doc = triangle(b);
  const std::string b64 = GltfBuilder::base64(b.bin);
  std::string unpadded = b64;
  while (!unpadded.empty() && unpadded.back() == '=') unpadded.pop_back();
  const cullkit::Scene reference = load(doc);
  const std::vector<std::string> spellings = {
      "data:application/octet-stream," + percent_encoded(b.bin),
      "data:application/gltf-buffer;base64," + b64,
      "DATA:Application/OCTET-STREAM;base64," + b64,
      "data:application/octet-stream;name=tri.bin;base64," + b64,
      "data:application/octet-stream;base64," + unpadded,
  };
  for (const std::string& uri : spellings) {
    doc["buffers"][0]["uri"] = uri;
    const cullkit::Scene s = load(doc);
    ASSERT_EQ(s.meshes.size(), 1u) << uri;
    EXPECT_EQ(s.meshes[0].primitives[0].positions, reference.meshes[0].primitives[0].positions) << uri;
  }
}

TEST(GltfDataUri, BadBufferUrisAreRefusedAtTheUri) {
  GltfBuilder b;
  json doc = triangle(b);
  const std::string b64 = GltfBuilder::base64(b.bin);
  for (const std::string& uri : std::vector<std::string>{
           "data:application/octet-stream2;base64," + b64,  // not a buffer media type
           "data:;base64," + b64,                           // text/plain by default
           "data:image/png;base64," + b64,                  // an image type for a buffer
           "data:application/octet-stream;;base64," + b64,  // empty parameter
           "data:application/octet-stream;base64," + b64.substr(0, 5) + "`" + b64.substr(5),
           "data:application/octet-stream;base64,A",  // a lone digit encodes nothing
           "data:application/octet-stream,%4",        // truncated escape
           "data:application/octet-stream;base64",    // no comma
       }) {
    doc["buffers"][0]["uri"] = uri;
    EXPECT_EQ(error_path(doc), "buffers[0].uri") << uri;
  }
}

TEST(GltfDataUri, ImagesTakeAnyMediaTypeAndAreNeverDecoded) {
  GltfBuilder b;
  json doc = triangle(b);
  doc["images"] = {{{"uri", "data:image/x-cullkit;base64,AAAA"}}, {{"uri", "data:text/plain,hello%20world"}}};
  const cullkit::Scene s = load(doc);
  int media_warnings = 0;
  for (const std::string& w : s.warnings) media_warnings += w.find("media type") != std::string::npos ? 1 : 0;
  EXPECT_EQ(media_warnings, 2);
  doc["images"][1]["uri"] = "data:image/png;base64,@@@@";
  EXPECT_EQ(error_path(doc), "images[1].uri");
}

}  // namespace
