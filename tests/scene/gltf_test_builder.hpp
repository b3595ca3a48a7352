#pragma once
// Builds small glTF documents in memory for loader tests: a JSON object plus one binary buffer
// written either as a base64 data URI (.gltf) or as the BIN chunk of a GLB.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace cullkit::test {

/// A glTF document under construction.
struct GltfBuilder {
  nlohmann::json doc = nlohmann::json{{"asset", {{"version", "2.0"}}}};
  std::vector<unsigned char> bin;

  /// Appends raw bytes (4-byte aligned) as a bufferView; returns its index.
  int add_view(const void* data, std::size_t bytes, int stride = 0) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    nlohmann::json view{{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (stride != 0) view["byteStride"] = stride;
    const auto* p = static_cast<const unsigned char*>(data);
    bin.insert(bin.end(), p, p + bytes);
    doc["bufferViews"].push_back(view);
    return static_cast<int>(doc["bufferViews"].size() - 1);
  }
  /// Adds an accessor over a new bufferView holding `values`.
  template <typename T>
  int add_accessor(const std::vector<T>& values, int component_type, const char* type, std::size_t count,
                   bool normalized = false) {
    const int view = add_view(values.data(), values.size() * sizeof(T));
    nlohmann::json a{
        {"bufferView", view}, {"componentType", component_type}, {"type", type}, {"count", count}};
    if (normalized) a["normalized"] = true;
    doc["accessors"].push_back(a);
    return static_cast<int>(doc["accessors"].size() - 1);
  }
  /// FLOAT VEC3 positions with exact min/max.
  int add_positions(const std::vector<float>& xyz) {
    const int a = add_accessor(xyz, 5126, "VEC3", xyz.size() / 3);
    std::vector<float> lo(3, 1e30f), hi(3, -1e30f);
    for (std::size_t i = 0; i < xyz.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], xyz[i]);
      hi[i % 3] = std::max(hi[i % 3], xyz[i]);
    }
    doc["accessors"][static_cast<std::size_t>(a)]["min"] = lo;
    doc["accessors"][static_cast<std::size_t>(a)]["max"] = hi;
    return a;
  }
  /// Adds a mesh with one primitive; returns the mesh index.
  int add_mesh(int positions, int indices, int mode = 4, int material = -1) {
    nlohmann::json prim{{"attributes", {{"POSITION", positions}}}, {"mode", mode}};
    if (indices >= 0) prim["indices"] = indices;
    if (material >= 0) prim["material"] = material;
    doc["meshes"].push_back({{"primitives", {prim}}});
    return static_cast<int>(doc["meshes"].size() - 1);
  }
  /// Adds a node; returns its index.
  int add_node(nlohmann::json node) {
    doc["nodes"].push_back(std::move(node));
    return static_cast<int>(doc["nodes"].size() - 1);
  }
  /// Sets scenes = [{nodes: roots}], scene = 0.
  void set_scene(const std::vector<int>& roots) {
    doc["scenes"] = nlohmann::json::array({{{"nodes", roots}}});
    doc["scene"] = 0;
  }

  static std::string base64(const std::vector<unsigned char>& data) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (std::size_t i = 0; i < data.size(); i += 3) {
      const std::uint32_t b0 = data[i];
      const std::uint32_t b1 = i + 1 < data.size() ? data[i + 1] : 0;
      const std::uint32_t b2 = i + 2 < data.size() ? data[i + 2] : 0;
      const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
      out += table[(v >> 18) & 63];
      out += table[(v >> 12) & 63];
      out += i + 1 < data.size() ? table[(v >> 6) & 63] : '=';
      out += i + 2 < data.size() ? table[v & 63] : '=';
    }
    return out;
  }
  /// The document as .gltf text with the buffer as a data URI.
  std::string gltf() const {
    nlohmann::json j = doc;
    if (!bin.empty()) {
      j["buffers"] = nlohmann::json::array(
          {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}});
    }
    return j.dump();
  }
  /// The document as a GLB with the buffer in the BIN chunk.
  std::vector<unsigned char> glb() const {
    GltfBuilder c = *this;
    if (!bin.empty()) c.doc["buffers"] = nlohmann::json::array({{{"byteLength", bin.size()}}});
    return c.glb_as_is();
  }
  /// The document as a GLB with `bin` as the BIN chunk and `doc`'s buffers as they are.
  std::vector<unsigned char> glb_as_is() const {
    std::string text = doc.dump();
    while (text.size() % 4 != 0) text += ' ';
    std::vector<unsigned char> b = bin;
    while (b.size() % 4 != 0) b.push_back(0);
    std::vector<unsigned char> out;
    const auto put = [&](std::uint32_t v) {
      unsigned char c[4];
      std::memcpy(c, &v, 4);
      out.insert(out.end(), c, c + 4);
    };
    const std::uint32_t total =
        static_cast<std::uint32_t>(12 + 8 + text.size() + (b.empty() ? 0 : 8 + b.size()));
    put(0x46546C67u);
    put(2);
    put(total);
    put(static_cast<std::uint32_t>(text.size()));
    put(0x4E4F534Au);
    out.insert(out.end(), text.begin(), text.end());
    if (!b.empty()) {
      put(static_cast<std::uint32_t>(b.size()));
      put(0x004E4942u);
      out.insert(out.end(), b.begin(), b.end());
    }
    return out;
  }
};

}  // namespace cullkit::test
