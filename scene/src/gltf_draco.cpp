// KHR_draco_mesh_compression: every primitive carrying the extension has its Draco stream
// decoded (Debian's libdraco) and the accessors of its indices and of the attributes the
// extension lists filled from the decoded mesh, in the accessors' declared component types, in
// a buffer of their own; the rest of the loader then reads them like any other accessor. The
// spec says such accessors ignore their bufferView, so any fallback data is replaced.
//
// Hostile streams: Draco sizes its allocations from counts inside the stream, so the stream's
// header (bitstream 2.2, the version the extension is written against) is read here first and
// its face and point counts must equal what the accessors declare, which were charged to the
// memory budget; only then is the decoder run. Decoder errors, attribute ids missing from the
// stream and decoded counts or component counts that differ from the accessors are LoadErrors
// naming the primitive's extension. Primitives sharing one stream (and accessors) decode once.
#include "gltf_internal.hpp"

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>

namespace cullkit::gltf_detail {

namespace {

constexpr const char* kDraco = "KHR_draco_mesh_compression";

/// Bytes charged per decoded face for Draco's own mesh (faces, corner table, point maps), on
/// top of the accessor data written from it; an estimate from Draco's data structures.
constexpr std::uint64_t kDracoBytesPerFace = 96;
/// Draco metadata nested deeper than this is refused (the header reader recurses).
constexpr int kMaxMetadataDepth = 16;

/// What the Draco header says before anything is decoded.
struct DracoHeader {
  bool edgebreaker{false};         ///< Edgebreaker (else sequential) connectivity.
  std::uint64_t faces{0};          ///< Faces of the mesh.
  std::uint64_t points{0};         ///< Sequential: points; edgebreaker: encoded vertices.
  std::uint64_t symbols{0};        ///< Edgebreaker: encoded symbols.
  std::uint64_t split_symbols{0};  ///< Edgebreaker: encoded split symbols.
};

/// Bounded reads of the Draco bitstream (spec 2.2, little endian, varUI32 as LEB128).
class DracoReader {
 public:
  DracoReader(std::span<const unsigned char> bytes, const std::string& path, const LoadContext& ctx)
      : bytes_(bytes), path_(path), ctx_(ctx) {}

  std::uint8_t u8() {
    need(1);
    return bytes_[pos_++];
  }
  std::uint16_t u16() {
    need(2);
    const auto v = static_cast<std::uint16_t>(bytes_[pos_] | (bytes_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  std::uint64_t var_u32() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 35; shift += 7) {
      const std::uint8_t b = u8();
      v |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if ((b & 0x80) == 0) {
        if (v > std::numeric_limits<std::uint32_t>::max()) bad("a varUI32 exceeds 32 bits");
        return v;
      }
    }
    bad("a varUI32 is longer than 5 bytes");
  }
  void skip(std::uint64_t n) {
    need(n);
    pos_ += static_cast<std::size_t>(n);
  }
  [[noreturn]] void bad(const std::string& what) const {
    ctx_.fail(path_, "the Draco stream is malformed: " + what);
  }

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - pos_) bad("truncated header (" + std::to_string(bytes_.size()) + " bytes)");
  }

  std::span<const unsigned char> bytes_;
  std::size_t pos_{0};
  const std::string& path_;
  const LoadContext& ctx_;
};

/// Skips one metadata element (entries and nested elements), per the Draco bitstream spec.
void skip_metadata_element(DracoReader& r, int depth) {
  if (depth > kMaxMetadataDepth) r.bad("metadata nested deeper than " + std::to_string(kMaxMetadataDepth));
  const std::uint64_t entries = r.var_u32();
  for (std::uint64_t i = 0; i < entries; ++i) {
    r.skip(r.u8());  // key
    r.skip(r.u8());  // value
  }
  const std::uint64_t subs = r.var_u32();
  for (std::uint64_t i = 0; i < subs; ++i) {
    r.skip(r.u8());  // key
    skip_metadata_element(r, depth + 1);
  }
}

/// Reads the header and the connectivity counts of a Draco mesh stream.
DracoHeader read_header(std::span<const unsigned char> bytes, const std::string& path,
                        const LoadContext& ctx) {
  DracoReader r(bytes, path, ctx);
  if (bytes.size() < 5 || std::memcmp(bytes.data(), "DRACO", 5) != 0) r.bad("no DRACO signature");
  r.skip(5);
  const std::uint8_t major = r.u8();
  const std::uint8_t minor = r.u8();
  if (major != 2 || minor != 2) {
    ctx.fail(path, "Draco bitstream version " + std::to_string(major) + "." + std::to_string(minor) +
                       " is not supported (KHR_draco_mesh_compression specifies 2.2)");
  }
  const std::uint8_t encoder_type = r.u8();
  if (encoder_type != 1) r.bad("not a triangular mesh (encoder type " + std::to_string(encoder_type) + ")");
  const std::uint8_t method = r.u8();
  if (method > 1) r.bad("unknown encoder method " + std::to_string(method));
  const std::uint16_t flags = r.u16();
  if ((flags & 0x8000u) != 0) {
    const std::uint64_t attribute_metadata = r.var_u32();
    for (std::uint64_t i = 0; i < attribute_metadata; ++i) {
      static_cast<void>(r.var_u32());  // attribute id
      skip_metadata_element(r, 0);
    }
    skip_metadata_element(r, 0);  // file metadata
  }
  DracoHeader h;
  h.edgebreaker = method == 1;
  if (h.edgebreaker) {
    static_cast<void>(r.u8());  // traversal type
    h.points = r.var_u32();
    h.faces = r.var_u32();
    static_cast<void>(r.u8());  // attribute data count
    h.symbols = r.var_u32();
    h.split_symbols = r.var_u32();
  } else {
    h.faces = r.var_u32();
    h.points = r.var_u32();
  }
  return h;
}

/// One accessor's identity in a decoded stream: the stream's bufferView and the attribute's
/// unique id (-1: the indices).
using AccessorSource = std::pair<int, std::int64_t>;

/// Writes `count` components converted from Draco's attribute value into `out`, typed as the
/// accessor's component type. Returns false when a value does not fit that type.
bool convert_value(const draco::PointAttribute& att, draco::AttributeValueIndex index, int component_type,
                   std::uint32_t count, unsigned char* out) {
  const auto n = static_cast<std::int8_t>(count);
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      std::int8_t v[4];
      if (!att.ConvertValue<std::int8_t>(index, n, v)) return false;
      std::memcpy(out, v, count);
      return true;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      std::uint8_t v[4];
      if (!att.ConvertValue<std::uint8_t>(index, n, v)) return false;
      std::memcpy(out, v, count);
      return true;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v[4];
      if (!att.ConvertValue<std::int16_t>(index, n, v)) return false;
      std::memcpy(out, v, 2 * count);
      return true;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v[4];
      if (!att.ConvertValue<std::uint16_t>(index, n, v)) return false;
      std::memcpy(out, v, 2 * count);
      return true;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v[4];
      if (!att.ConvertValue<std::uint32_t>(index, n, v)) return false;
      std::memcpy(out, v, 4 * count);
      return true;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v[4];
      if (!att.ConvertValue<float>(index, n, v)) return false;
      std::memcpy(out, v, 4 * count);
      return true;
    }
    default:
      return false;
  }
}

/// One stored component as a double (not normalised: min/max are in stored units).
double stored_component(const unsigned char* p, int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

class DracoDecoder {
 public:
  DracoDecoder(tinygltf::Model& model, PreparedDocument& doc, LoadContext& ctx)
      : m_(model), doc_(doc), ctx_(ctx) {}

  void run() {
    for (std::size_t mi = 0; mi < m_.meshes.size(); ++mi) {
      for (std::size_t pi = 0; pi < m_.meshes[mi].primitives.size(); ++pi) {
        tinygltf::Primitive& prim = m_.meshes[mi].primitives[pi];
        const auto ext = prim.extensions.find(kDraco);
        if (ext == prim.extensions.end()) continue;
        const std::string path =
            json_path("meshes", mi) + "." + json_path("primitives", pi) + ".extensions." + kDraco;
        decode_primitive(static_cast<int>(mi), static_cast<int>(pi), prim, ext->second, path);
      }
    }
  }

 private:
  /// The accessor index `value` names, checked to exist.
  const tinygltf::Accessor& accessor(int index, const std::string& path) const {
    if (index < 0 || static_cast<std::size_t>(index) >= m_.accessors.size()) {
      ctx_.fail(path, "accessor " + std::to_string(index) + " does not exist (there are " +
                          std::to_string(m_.accessors.size()) + ")");
    }
    return m_.accessors[static_cast<std::size_t>(index)];
  }

  void decode_primitive(int mi, int pi, tinygltf::Primitive& prim, const tinygltf::Value& ext,
                        const std::string& path) {
    if (!ext.IsObject()) ctx_.fail(path, "expected an object");
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP) {
      ctx_.fail(path, "needs the primitive's mode to be TRIANGLES (4) or TRIANGLE_STRIP (5), got " +
                          std::to_string(prim.mode));
    }
    const std::uint64_t view_index = extension_uint(ext, "bufferView", true, 0, path, ctx_);
    if (view_index >= m_.bufferViews.size()) {
      ctx_.fail(path + ".bufferView", "bufferView " + std::to_string(view_index) +
                                          " does not exist (there are " +
                                          std::to_string(m_.bufferViews.size()) + ")");
    }
    const tinygltf::Value& attrs = ext.Get("attributes");
    if (!ext.Has("attributes") || !attrs.IsObject())
      ctx_.fail(path + ".attributes", "required object is missing");

    // The accessors the stream fills: indices (-1) and each listed attribute by unique id.
    struct Target {
      int accessor;
      std::int64_t id;
      std::string path;
    };
    std::vector<Target> targets;
    int index_accessor = prim.indices;
    if (const auto it = doc_.detached_indices.find({mi, pi}); it != doc_.detached_indices.end()) {
      index_accessor = it->second;
    }
    if (index_accessor < 0) ctx_.fail(path, "a Draco-compressed primitive needs an indices accessor");
    targets.push_back({index_accessor, -1, path + " (indices)"});
    for (const std::string& name : attrs.Keys()) {
      const std::string apath = path + ".attributes." + name;
      const auto it = prim.attributes.find(name);
      if (it == prim.attributes.end()) ctx_.fail(apath, "not an attribute of the primitive");
      const std::uint64_t id = extension_uint(attrs, name.c_str(), true, 0, path + ".attributes", ctx_);
      if (id > std::numeric_limits<std::uint32_t>::max()) ctx_.fail(apath, "attribute id exceeds 32 bits");
      targets.push_back({it->second, static_cast<std::int64_t>(id), apath});
    }

    // Accessors decoded before from the same stream are done; a different stream is a conflict.
    const int view = static_cast<int>(view_index);
    bool all_done = true;
    for (const Target& t : targets) {
      const tinygltf::Accessor& a = accessor(t.accessor, t.path);
      if (element_size(a.componentType, a.type) == 0 || component_count(a.type) > 4) {
        ctx_.fail(json_path("accessors", static_cast<std::size_t>(t.accessor)),
                  "not a SCALAR or VECn accessor of a known component type (it is filled from Draco)");
      }
      const auto done = filled_.find(t.accessor);
      if (done == filled_.end()) {
        all_done = false;
      } else if (done->second != AccessorSource{view, t.id}) {
        ctx_.fail(t.path, "accessor " + std::to_string(t.accessor) +
                              " is also filled from another Draco stream or attribute");
      }
    }
    if (all_done && prim.mode == TINYGLTF_MODE_TRIANGLES) return;

    const tinygltf::BufferView& bv = m_.bufferViews[static_cast<std::size_t>(view)];
    if (bv.buffer < 0 || static_cast<std::size_t>(bv.buffer) >= m_.buffers.size()) {
      ctx_.fail(path + ".bufferView", "its buffer " + std::to_string(bv.buffer) + " does not exist");
    }
    const auto b = static_cast<std::size_t>(bv.buffer);
    if (b < doc_.buffer_missing.size() && doc_.buffer_missing[b]) {
      ctx_.fail(path + ".bufferView",
                "reads " + json_path("buffers", b) + ", which has no uri and hence no data");
    }
    const std::vector<unsigned char>& data = m_.buffers[b].data;
    if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset) {
      ctx_.fail(path + ".bufferView",
                json_path("bufferViews", static_cast<std::size_t>(view)) + " range exceeds its buffer");
    }
    const std::span<const unsigned char> stream(data.data() + bv.byteOffset, bv.byteLength);

    // Header counts against the declared accessors, before Draco allocates anything.
    const DracoHeader h = read_header(stream, path, ctx_);
    const tinygltf::Accessor& ia = m_.accessors[static_cast<std::size_t>(index_accessor)];
    const bool strip = prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP;
    const std::uint64_t declared_faces = strip ? (ia.count >= 3 ? ia.count - 2 : 0) : ia.count / 3;
    if ((!strip && ia.count % 3 != 0) || h.faces != declared_faces) {
      ctx_.fail(path, "the Draco stream has " + std::to_string(h.faces) + " faces but " +
                          json_path("accessors", static_cast<std::size_t>(index_accessor)) + " declares " +
                          std::to_string(ia.count) + " indices");
    }
    if (h.faces > ctx_.options.max_triangles) {
      ctx_.fail(path, "more than max_triangles = " + std::to_string(ctx_.options.max_triangles) + " faces");
    }
    std::uint64_t declared_points = 0;
    std::uint64_t accessor_bytes = 0;
    for (const Target& t : targets) {
      const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(t.accessor)];
      const std::uint64_t count = t.id < 0 ? 3 * h.faces : a.count;
      accessor_bytes += count * element_size(a.componentType, a.type);
      if (t.id < 0) continue;
      if (declared_points != 0 && a.count != declared_points) {
        ctx_.fail(t.path, "attribute accessors of one Draco primitive declare different counts");
      }
      declared_points = a.count;
    }
    if (declared_points == 0) ctx_.fail(path + ".attributes", "lists no attribute (POSITION is needed)");
    const bool points_ok = h.edgebreaker ? h.points <= declared_points : h.points == declared_points;
    if (!points_ok || (h.edgebreaker && (h.symbols > h.faces || h.split_symbols > h.faces))) {
      ctx_.fail(path, "the Draco stream's header (" + std::to_string(h.points) + " points, " +
                          std::to_string(h.symbols) + " symbols) does not match the " +
                          std::to_string(declared_points) + " points the accessors declare");
    }
    ctx_.charge(h.faces * kDracoBytesPerFace + accessor_bytes, path,
                "decoding the Draco stream (" + std::to_string(h.faces) + " faces)");

    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(stream.data()), stream.size());
    std::unique_ptr<draco::Mesh> mesh;
    try {
      draco::Decoder decoder;
      auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
      if (!decoded.ok())
        ctx_.fail(path, "the Draco stream does not decode: " + decoded.status().error_msg_string());
      mesh = std::move(decoded).value();
    } catch (const std::exception& e) {
      ctx_.fail(path, std::string("the Draco stream does not decode: ") + e.what());
    }
    if (mesh == nullptr) ctx_.fail(path, "the Draco stream does not decode to a mesh");
    if (mesh->num_faces() != h.faces || mesh->num_points() != declared_points) {
      ctx_.fail(path, "the Draco stream decodes to " + std::to_string(mesh->num_faces()) + " faces and " +
                          std::to_string(mesh->num_points()) + " points, the accessors declare " +
                          std::to_string(h.faces) + " and " + std::to_string(declared_points));
    }

    tinygltf::Buffer out;
    out.data.reserve(static_cast<std::size_t>(accessor_bytes + 4 * targets.size()));
    for (const Target& t : targets) {
      tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(t.accessor)];
      while (out.data.size() % 4 != 0) out.data.push_back(0);  // component alignment
      const std::size_t offset = out.data.size();
      const std::uint32_t esize = element_size(a.componentType, a.type);
      if (t.id < 0) {
        write_indices(*mesh, a, esize, t.path, out.data);
        if (strip) a.count = static_cast<std::size_t>(3 * h.faces);  // written as a list
      } else {
        write_attribute(*mesh, a, static_cast<std::uint32_t>(t.id), esize, t.path, out.data);
      }
      tinygltf::BufferView v;
      v.buffer = static_cast<int>(m_.buffers.size());
      v.byteOffset = offset;
      v.byteLength = out.data.size() - offset;
      if (v.byteLength == 0) ctx_.fail(t.path, "no decoded data");
      m_.bufferViews.push_back(v);
      a.bufferView = static_cast<int>(m_.bufferViews.size() - 1);
      a.byteOffset = 0;
      filled_[t.accessor] = {view, t.id};
    }
    if (strip) prim.mode = TINYGLTF_MODE_TRIANGLES;
    doc_.buffer_missing.resize(m_.buffers.size(), false);
    doc_.buffer_declared_length.resize(m_.buffers.size(), 0);
    doc_.buffer_missing.push_back(false);
    doc_.buffer_declared_length.push_back(out.data.size());
    m_.buffers.push_back(std::move(out));
  }

  void write_indices(const draco::Mesh& mesh, const tinygltf::Accessor& a, std::uint32_t esize,
                     const std::string& path, std::vector<unsigned char>& out) const {
    if (a.type != TINYGLTF_TYPE_SCALAR) ctx_.fail(path, "the indices accessor must be SCALAR");
    const std::uint64_t limit = esize == 1 ? 0xffu : esize == 2 ? 0xffffu : 0xffffffffu;
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      ctx_.fail(path, "the indices accessor must have an unsigned integer component type");
    }
    const std::size_t base = out.size();
    out.resize(base + static_cast<std::size_t>(mesh.num_faces()) * 3 * esize);
    unsigned char* dst = out.data() + base;
    for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
      const draco::Mesh::Face& face = mesh.face(f);
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t v = face[c].value();
        if (v > limit)
          ctx_.fail(path, "decoded index " + std::to_string(v) + " does not fit the component type");
        if (esize == 1) {
          *dst = static_cast<unsigned char>(v);
        } else if (esize == 2) {
          const auto s = static_cast<std::uint16_t>(v);
          std::memcpy(dst, &s, 2);
        } else {
          std::memcpy(dst, &v, 4);
        }
        dst += esize;
      }
    }
  }

  void write_attribute(const draco::Mesh& mesh, tinygltf::Accessor& a, std::uint32_t id, std::uint32_t esize,
                       const std::string& path, std::vector<unsigned char>& out) const {
    const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(id);
    if (att == nullptr) ctx_.fail(path, "attribute id " + std::to_string(id) + " is not in the Draco stream");
    const std::uint32_t comps = component_count(a.type);
    if (att->num_components() != comps) {
      ctx_.fail(path, "the Draco attribute has " + std::to_string(att->num_components()) +
                          " components, the accessor " + std::to_string(comps));
    }
    if (att->size() == 0) ctx_.fail(path, "the Draco attribute has no values");
    const std::size_t base = out.size();
    out.resize(base + static_cast<std::size_t>(mesh.num_points()) * esize);
    unsigned char* dst = out.data() + base;
    for (draco::PointIndex p(0); p < mesh.num_points(); ++p) {
      const draco::AttributeValueIndex value = att->mapped_index(p);
      if (value.value() >= att->size()) {
        ctx_.fail(path,
                  "point " + std::to_string(p.value()) + " maps to a value the attribute does not have");
      }
      if (!convert_value(*att, value, a.componentType, comps, dst)) {
        ctx_.fail(path, "the value of point " + std::to_string(p.value()) +
                            " does not convert to the accessor's component type");
      }
      dst += esize;
    }
    // Encoders write the min/max of the data before quantization; the decoded data is what the
    // extension says the accessor holds, so its bounds replace them (no spurious mismatch warning).
    if (a.minValues.size() == comps && a.maxValues.size() == comps) {
      const std::uint32_t csize = component_size(a.componentType);
      std::vector<double> lo(comps, std::numeric_limits<double>::infinity());
      std::vector<double> hi(comps, -std::numeric_limits<double>::infinity());
      for (const unsigned char* e = out.data() + base; e < dst; e += esize) {
        for (std::uint32_t c = 0; c < comps; ++c) {
          const double v = stored_component(e + c * csize, a.componentType);
          lo[c] = std::min(lo[c], v);
          hi[c] = std::max(hi[c], v);
        }
      }
      a.minValues = std::move(lo);
      a.maxValues = std::move(hi);
    }
  }

  tinygltf::Model& m_;
  PreparedDocument& doc_;
  LoadContext& ctx_;
  std::map<int, AccessorSource> filled_;  // accessor -> the stream and attribute it was filled from
};

}  // namespace

void decode_draco(tinygltf::Model& model, PreparedDocument& doc, LoadContext& ctx) {
  DracoDecoder(model, doc, ctx).run();
}

}  // namespace cullkit::gltf_detail
