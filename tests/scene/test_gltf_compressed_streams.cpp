// Compressed streams made here with meshoptimizer's and Draco's encoders (no tools needed): a cube
// decodes to its exact (meshopt) or quantized (Draco) geometry with every mode and filter, and
// broken streams (truncated, wrong counts, wrong mode, stride or filter, corrupt headers, every
// single-byte corruption) are refused with a LoadError naming the JSON path; none may crash
// (run under ASan/UBSan in CI).
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "gltf_test_builder.hpp"

namespace cullkit {
namespace {

using test::GltfBuilder;

/// The unit cube: 8 corners, 12 outward triangles.
const std::vector<float> kCube = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
const std::vector<std::uint16_t> kCubeIndices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                                 3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};

Scene load(const std::vector<unsigned char>& glb) {
  return load_gltf_from_memory(glb.data(), glb.size(), {}, "stream.glb");
}

/// Loads and expects a LoadError whose JSON path contains `path` and message contains `words`.
void expect_refused(const std::vector<unsigned char>& glb, const std::string& path,
                    const std::string& words) {
  try {
    const Scene s = load(glb);
    ADD_FAILURE() << "loaded; expected an error at " << path << " (" << words << ")";
  } catch (const LoadError& e) {
    EXPECT_NE(e.json_path().find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

/// A meshopt-compressed cube in a GLB: buffer 0 the BIN chunk with the streams, buffer 1 the
/// fallback without data; view 0 positions (ATTRIBUTES), view 1 indices.
struct MeshoptCube {
  GltfBuilder b;
  std::vector<unsigned char> vertices, indices;
  int stride{12};

  /// `exp_bits` > 0: positions through the EXPONENTIAL filter (stride 12); `sequence`: indices
  /// as INDICES (else TRIANGLES).
  explicit MeshoptCube(int exp_bits = 0, bool sequence = false) {
    std::vector<unsigned char> raw(kCube.size() * 4);
    if (exp_bits > 0) {
      meshopt_encodeFilterExp(raw.data(), 8, 12, exp_bits, kCube.data());
    } else {
      std::memcpy(raw.data(), kCube.data(), raw.size());
    }
    vertices.resize(meshopt_encodeVertexBufferBound(8, 12));
    vertices.resize(meshopt_encodeVertexBuffer(vertices.data(), vertices.size(), raw.data(), 8, 12));
    std::vector<unsigned int> idx(kCubeIndices.begin(), kCubeIndices.end());
    if (sequence) {
      indices.resize(meshopt_encodeIndexSequenceBound(36, 8));
      indices.resize(meshopt_encodeIndexSequence(indices.data(), indices.size(), idx.data(), 36));
    } else {
      indices.resize(meshopt_encodeIndexBufferBound(36, 8));
      indices.resize(meshopt_encodeIndexBuffer(indices.data(), indices.size(), idx.data(), 36));
    }
    const int vv = b.add_view(vertices.data(), vertices.size());
    const int iv = b.add_view(indices.data(), indices.size());
    auto& views = b.doc["bufferViews"];
    nlohmann::json vext = views[static_cast<std::size_t>(vv)];
    nlohmann::json iext = views[static_cast<std::size_t>(iv)];
    vext["byteStride"] = 12;
    vext["count"] = 8;
    vext["mode"] = "ATTRIBUTES";
    if (exp_bits > 0) vext["filter"] = "EXPONENTIAL";
    iext["byteStride"] = 2;
    iext["count"] = 36;
    iext["mode"] = sequence ? "INDICES" : "TRIANGLES";
    views[static_cast<std::size_t>(vv)] = {{"buffer", 1},
                                           {"byteOffset", 0},
                                           {"byteLength", 96},
                                           {"byteStride", 12},
                                           {"extensions", {{"EXT_meshopt_compression", vext}}}};
    views[static_cast<std::size_t>(iv)] = {{"buffer", 1},
                                           {"byteOffset", 96},
                                           {"byteLength", 72},
                                           {"extensions", {{"EXT_meshopt_compression", iext}}}};
    b.doc["accessors"] = {{{"bufferView", 0},
                           {"componentType", 5126},
                           {"type", "VEC3"},
                           {"count", 8},
                           {"min", {0, 0, 0}},
                           {"max", {1, 1, 1}}},
                          {{"bufferView", 1}, {"componentType", 5123}, {"type", "SCALAR"}, {"count", 36}}};
    b.add_mesh(0, 1);
    b.set_scene({b.add_node({{"mesh", 0}})});
    b.doc["extensionsUsed"] = {"EXT_meshopt_compression"};
    b.doc["extensionsRequired"] = {"EXT_meshopt_compression"};
  }
  /// The extension object of view `v`.
  nlohmann::json& ext(int v) {
    return b.doc["bufferViews"][static_cast<std::size_t>(v)]["extensions"]["EXT_meshopt_compression"];
  }
  /// The GLB with buffer 1 the fallback of `fallback_length` bytes and no uri (never read).
  std::vector<unsigned char> glb(std::uint64_t fallback_length = 168) const {
    GltfBuilder c = b;
    c.doc["buffers"] = {{{"byteLength", c.bin.size()}},
                        {{"byteLength", fallback_length},
                         {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}};
    return c.glb_as_is();
  }
};

void expect_cube(const Scene& s, float tolerance) {
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.meshes[0].primitives.size(), 1u);
  const Primitive& p = s.meshes[0].primitives[0];
  ASSERT_EQ(p.indices.size(), 36u);
  ASSERT_EQ(s.meshes[0].triangle_count(), 12u);
  // Same triangles (as corner positions), whatever the vertex order the codec chose.
  for (std::size_t t = 0; t < 12; ++t) {
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 want(kCube[3 * kCubeIndices[3 * t + k]], kCube[3 * kCubeIndices[3 * t + k] + 1],
                           kCube[3 * kCubeIndices[3 * t + k] + 2]);
      bool found = false;
      for (std::size_t u = 0; u < 12 && !found; ++u) {
        for (int r = 0; r < 3 && !found; ++r) {
          bool same = true;
          for (int j = 0; j < 3; ++j) {
            const glm::vec3 got = p.positions[p.indices[3 * u + static_cast<std::size_t>((r + j) % 3)]];
            const glm::vec3 ref(kCube[3 * kCubeIndices[3 * t + static_cast<std::size_t>(j)]],
                                kCube[3 * kCubeIndices[3 * t + static_cast<std::size_t>(j)] + 1],
                                kCube[3 * kCubeIndices[3 * t + static_cast<std::size_t>(j)] + 2]);
            same = same && glm::length(got - ref) <= tolerance;
          }
          found = same;
        }
      }
      EXPECT_TRUE(found) << "triangle " << t << " (corner " << want.x << " " << want.y << " " << want.z
                         << ") missing or rewound";
    }
  }
}

TEST(GltfMeshopt, CubeDecodesExactlyInEveryMode) {
  expect_cube(load(MeshoptCube().glb()), 0.0f);
  expect_cube(load(MeshoptCube(0, true).glb()), 0.0f);
  // EXPONENTIAL with 16-bit mantissas represents 0 and 1 exactly.
  expect_cube(load(MeshoptCube(16).glb()), 0.0f);
  const Scene s = load(MeshoptCube().glb());
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
}

TEST(GltfMeshopt, OctahedralNormals) {
  MeshoptCube c;
  // NORMAL: 8 unit vectors, 8-bit octahedral (stride 4).
  std::vector<float> normals;
  for (int i = 0; i < 8; ++i) {
    glm::vec3 n =
        glm::normalize(glm::vec3(kCube[3 * i] - 0.5f, kCube[3 * i + 1] - 0.5f, kCube[3 * i + 2] - 0.5f));
    normals.insert(normals.end(), {n.x, n.y, n.z, 0.0f});
  }
  std::vector<unsigned char> oct(8 * 4);
  meshopt_encodeFilterOct(oct.data(), 8, 4, 8, normals.data());
  std::vector<unsigned char> enc(meshopt_encodeVertexBufferBound(8, 4));
  enc.resize(meshopt_encodeVertexBuffer(enc.data(), enc.size(), oct.data(), 8, 4));
  const int view = c.b.add_view(enc.data(), enc.size());
  nlohmann::json ext = c.b.doc["bufferViews"][static_cast<std::size_t>(view)];
  ext["byteStride"] = 4;
  ext["count"] = 8;
  ext["mode"] = "ATTRIBUTES";
  ext["filter"] = "OCTAHEDRAL";
  c.b.doc["bufferViews"][static_cast<std::size_t>(view)] = {
      {"buffer", 1},
      {"byteOffset", 168},
      {"byteLength", 32},
      {"byteStride", 4},
      {"extensions", {{"EXT_meshopt_compression", ext}}}};
  c.b.doc["accessors"].push_back(
      {{"bufferView", view}, {"componentType", 5120}, {"type", "VEC3"}, {"count", 8}, {"normalized", true}});
  c.b.doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 2;
  c.b.doc["extensionsUsed"].push_back("KHR_mesh_quantization");
  c.b.doc["extensionsRequired"].push_back("KHR_mesh_quantization");
  const Scene s = load(c.glb(200));  // the fallback now spans the normals too
  const Primitive& p = s.meshes[0].primitives[0];
  ASSERT_EQ(p.normals.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const glm::vec3 want(normals[4 * i], normals[4 * i + 1], normals[4 * i + 2]);
    // The vertex order is the file's (meshopt keeps it): 8-bit octahedral error < 0.03.
    EXPECT_LT(glm::length(glm::normalize(p.normals[i]) - want), 0.03f) << "normal " << i;
  }
}

TEST(GltfMeshopt, BrokenStreamsAreRefused) {
  const std::string v0 = "bufferViews[0].extensions.EXT_meshopt_compression";
  const std::string v1 = "bufferViews[1].extensions.EXT_meshopt_compression";
  {  // truncated: the stream ends early
    MeshoptCube c;
    c.ext(0)["byteLength"] = c.vertices.size() / 2;
    expect_refused(c.glb(), v0, "does not decode");
    MeshoptCube d;
    d.ext(1)["byteLength"] = 5;
    expect_refused(d.glb(), v1, "does not decode");
  }
  {  // the compressed range leaves its buffer
    MeshoptCube c;
    c.ext(1)["byteLength"] = 100000;
    expect_refused(c.glb(), v1, "exceeds");
  }
  {  // wrong counts: more elements than the view holds, or than the stream has
    MeshoptCube c;
    c.ext(0)["count"] = 9;
    expect_refused(c.glb(), v0 + ".count", "do not fit");
    MeshoptCube d;
    d.ext(1)["count"] = 35;
    expect_refused(d.glb(), v1 + ".count", "multiple of 3");
    MeshoptCube e;
    e.ext(1)["count"] = 0;
    expect_refused(e.glb(), v1 + ".count", "at least 1");
    MeshoptCube f;
    f.ext(1)["count"] = 33;  // a valid-looking count the stream does not hold
    f.b.doc["accessors"][1]["count"] = 33;
    expect_refused(f.glb(), v1, "does not decode");
  }
  {  // wrong mode
    MeshoptCube c;
    c.ext(0)["mode"] = "TRIANGLES";  // a vertex stream with stride 12 as indices
    expect_refused(c.glb(), v0 + ".byteStride", "2 or 4");
    MeshoptCube d;
    d.ext(0)["mode"] = "VERTICES";
    expect_refused(d.glb(), v0 + ".mode", "unknown mode");
    MeshoptCube e;
    e.ext(1)["mode"] = "ATTRIBUTES";  // indices as a vertex stream: stride 2
    expect_refused(e.glb(), v1 + ".byteStride", "multiple of 4");
    MeshoptCube f;
    f.ext(0).erase("mode");
    expect_refused(f.glb(), v0 + ".mode", "missing");
  }
  {  // wrong filter
    MeshoptCube c;
    c.ext(0)["filter"] = "OCTAHEDRAL";  // needs stride 4 or 8
    expect_refused(c.glb(), v0 + ".byteStride", "OCTAHEDRAL");
    MeshoptCube d;
    d.ext(0)["filter"] = "QUATERNION";
    expect_refused(d.glb(), v0 + ".byteStride", "QUATERNION");
    MeshoptCube e;
    e.ext(0)["filter"] = "COLOR";
    expect_refused(e.glb(), v0 + ".filter", "unknown filter");
    MeshoptCube f;
    f.ext(1)["filter"] = "EXPONENTIAL";
    expect_refused(f.glb(), v1 + ".filter", "ATTRIBUTES only");
  }
  {  // stride disagreeing with the view, missing or negative properties, a missing buffer
    MeshoptCube c;
    c.b.doc["bufferViews"][0]["byteStride"] = 16;
    c.ext(0)["byteStride"] = 12;
    expect_refused(c.glb(), v0 + ".byteStride", "differs");
    MeshoptCube d;
    d.ext(0).erase("byteLength");
    expect_refused(d.glb(), v0 + ".byteLength", "missing");
    MeshoptCube e;
    e.ext(0)["byteOffset"] = -4;
    expect_refused(e.glb(), v0 + ".byteOffset", "non-negative");
    MeshoptCube f;
    f.ext(0)["buffer"] = 7;
    expect_refused(f.glb(), v0 + ".buffer", "does not exist");
    MeshoptCube g;
    g.ext(0)["buffer"] = 1;  // the fallback, which has no data
    expect_refused(g.glb(), v0 + ".buffer", "no uri");
  }
  {  // an unsupported stream version (header byte 0xa0 -> 0xa5)
    MeshoptCube c;
    c.b.bin[0] = 0xa5;
    expect_refused(c.glb(), v0, "unsupported stream version");
  }
  {  // a view without the extension reading the fallback buffer: no data
    MeshoptCube c;
    c.b.doc["bufferViews"][1].erase("extensions");
    expect_refused(c.glb(), "indices", "buffers[1]");
  }
}

TEST(GltfMeshopt, OptionalExtensionFallsBackToUncompressedData) {
  // Buffer 0 (the BIN chunk) holds the uncompressed cube, buffer 1 the compressed streams, absent.
  MeshoptCube c;
  c.b.bin.clear();
  c.b.bin.resize(168);
  std::memcpy(c.b.bin.data(), kCube.data(), 96);
  std::memcpy(c.b.bin.data() + 96, kCubeIndices.data(), 72);
  for (int v = 0; v < 2; ++v) {
    c.b.doc["bufferViews"][static_cast<std::size_t>(v)]["buffer"] = 0;
    c.ext(v)["buffer"] = 1;
  }
  c.b.doc["buffers"] = {{{"byteLength", 168}}, {{"byteLength", c.vertices.size() + c.indices.size() + 4}}};
  expect_refused(c.b.glb_as_is(), "bufferViews[0].extensions.EXT_meshopt_compression.buffer", "no uri");
  c.b.doc.erase("extensionsRequired");
  const Scene s = load(c.b.glb_as_is());
  expect_cube(s, 0.0f);
  EXPECT_TRUE(std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
    return w.find("uncompressed fallback") != std::string::npos;
  }));
}

TEST(GltfMeshopt, EverySingleByteCorruptionLoadsOrIsRefused) {
  const MeshoptCube clean;
  std::size_t refused = 0, loaded = 0;
  for (std::size_t i = 0; i < clean.b.bin.size(); ++i) {
    for (const unsigned char x : {0x01, 0x80, 0xff}) {
      MeshoptCube c;
      c.b.bin[i] ^= x;
      try {
        const Scene s = load(c.glb());
        ++loaded;  // garbage that decodes: indices were range-checked, positions finite
        for (const Primitive& p : s.meshes[0].primitives)
          for (const std::uint32_t k : p.indices) ASSERT_LT(k, p.positions.size());
      } catch (const LoadError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0u);
  EXPECT_EQ(loaded + refused, 3 * clean.b.bin.size());
}

/// A Draco-compressed cube: one bufferView with the stream, accessors without bufferViews.
struct DracoCube {
  GltfBuilder b;
  std::vector<unsigned char> stream;
  std::size_t points{0};
  std::uint32_t position_id{0};

  explicit DracoCube(int method = draco::MESH_EDGEBREAKER_ENCODING) {
    draco::TriangleSoupMeshBuilder builder;
    builder.Start(12);
    const int att = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    for (int f = 0; f < 12; ++f) {
      builder.SetAttributeValuesForFace(att, draco::FaceIndex(f), &kCube[3 * kCubeIndices[3 * f]],
                                        &kCube[3 * kCubeIndices[3 * f + 1]],
                                        &kCube[3 * kCubeIndices[3 * f + 2]]);
    }
    std::unique_ptr<draco::Mesh> mesh = builder.Finalize();
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 11);
    encoder.SetEncodingMethod(method);
    draco::EncoderBuffer out;
    EXPECT_TRUE(encoder.EncodeMeshToBuffer(*mesh, &out).ok());
    stream.assign(out.data(), out.data() + out.size());
    // The decoded point count is what the accessors must declare.
    draco::DecoderBuffer in;
    in.Init(out.data(), out.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in).value();
    points = decoded->num_points();
    position_id = decoded->GetNamedAttribute(draco::GeometryAttribute::POSITION)->unique_id();

    b.add_view(stream.data(), stream.size());
    b.doc["accessors"] = {{{"componentType", 5126},
                           {"type", "VEC3"},
                           {"count", points},
                           {"min", {0, 0, 0}},
                           {"max", {1, 1, 1}}},
                          {{"componentType", 5123}, {"type", "SCALAR"}, {"count", 36}}};
    b.add_mesh(0, 1);
    prim()["extensions"] = {
        {"KHR_draco_mesh_compression", {{"bufferView", 0}, {"attributes", {{"POSITION", position_id}}}}}};
    b.set_scene({b.add_node({{"mesh", 0}})});
    b.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
    b.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  }
  nlohmann::json& prim() { return b.doc["meshes"][0]["primitives"][0]; }
  nlohmann::json& ext() { return prim()["extensions"]["KHR_draco_mesh_compression"]; }
};

const std::string kDracoPath = "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression";

TEST(GltfDraco, CubeDecodesWithBothEncoderMethods) {
  for (const int method : {draco::MESH_EDGEBREAKER_ENCODING, draco::MESH_SEQUENTIAL_ENCODING}) {
    SCOPED_TRACE(method);
    DracoCube c(method);
    // 11 bits over a unit box: error <= 1 / 2047.
    const Scene s = load(c.b.glb());
    expect_cube(s, 1.0f / 2047.0f);
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
    const std::string text = c.b.gltf();
    expect_cube(load_gltf_from_memory(text.data(), text.size(), {}, "stream.gltf"), 1.0f / 2047.0f);
  }
}

TEST(GltfDraco, BrokenStreamsAreRefused) {
  {  // truncated
    DracoCube c;
    c.b.doc["bufferViews"][0]["byteLength"] = c.stream.size() / 2;
    expect_refused(c.b.glb(), kDracoPath, "does not decode");
    DracoCube d;
    d.b.doc["bufferViews"][0]["byteLength"] = 9;
    expect_refused(d.b.glb(), kDracoPath, "truncated header");
  }
  {  // wrong counts
    DracoCube c;
    c.b.doc["accessors"][1]["count"] = 30;
    expect_refused(c.b.glb(), kDracoPath, "12 faces");
    DracoCube d;
    d.b.doc["accessors"][0]["count"] = c.points + 100;
    expect_refused(d.b.glb(), kDracoPath, "points");
  }
  {  // wrong mode
    DracoCube c;
    c.prim()["mode"] = 0;
    expect_refused(c.b.glb(), kDracoPath, "TRIANGLES");
    DracoCube d;
    d.prim()["mode"] = 6;
    expect_refused(d.b.glb(), kDracoPath, "TRIANGLES");
  }
  {  // attributes: an id not in the stream, a name the primitive does not have, a wrong type
    DracoCube c;
    c.ext()["attributes"]["POSITION"] = 7;
    expect_refused(c.b.glb(), kDracoPath + ".attributes.POSITION", "not in the Draco stream");
    DracoCube d;
    d.ext()["attributes"]["NORMAL"] = 0;
    expect_refused(d.b.glb(), kDracoPath + ".attributes.NORMAL", "not an attribute of the primitive");
    DracoCube e;
    e.b.doc["accessors"][0]["type"] = "VEC2";
    expect_refused(e.b.glb(), kDracoPath + ".attributes.POSITION", "components");
    DracoCube f;
    f.ext().erase("attributes");
    expect_refused(f.b.glb(), kDracoPath + ".attributes", "missing");
    DracoCube g;
    g.ext()["bufferView"] = 3;
    expect_refused(g.b.glb(), kDracoPath + ".bufferView", "does not exist");
  }
  {  // corrupt headers: signature, version, encoder type, a face count the accessors do not have
    DracoCube c;
    c.b.bin[0] = 'X';
    expect_refused(c.b.glb(), kDracoPath, "signature");
    DracoCube d;
    d.b.bin[5] = 3;
    expect_refused(d.b.glb(), kDracoPath, "version 3.2");
    DracoCube e;
    e.b.bin[7] = 0;
    expect_refused(e.b.glb(), kDracoPath, "not a triangular mesh");
    DracoCube f;
    f.b.bin[8] = 9;
    expect_refused(f.b.glb(), kDracoPath, "encoder method");
  }
  {  // indices that do not fit the accessor's component type are refused, not truncated
    DracoCube c;
    c.b.doc["accessors"][1]["componentType"] = 5121;
    EXPECT_NO_THROW(static_cast<void>(load(c.b.glb())));  // 8 points fit in a byte
    c.b.doc["accessors"][1]["componentType"] = 5126;
    expect_refused(c.b.glb(), kDracoPath, "unsigned integer");
  }
}

TEST(GltfDraco, EverySingleByteCorruptionLoadsOrIsRefused) {
  const DracoCube clean;
  std::size_t refused = 0, loaded = 0;
  for (std::size_t i = 0; i < clean.stream.size(); ++i) {
    for (const unsigned char x : {0x01, 0x80, 0xff}) {
      DracoCube c;
      c.b.bin[i] ^= x;
      try {
        const Scene s = load(c.b.glb());
        ++loaded;
        for (const Primitive& p : s.meshes[0].primitives)
          for (const std::uint32_t k : p.indices) ASSERT_LT(k, p.positions.size());
      } catch (const LoadError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 0u);
  EXPECT_EQ(loaded + refused, 3 * clean.stream.size());
}

}  // namespace
}  // namespace cullkit
