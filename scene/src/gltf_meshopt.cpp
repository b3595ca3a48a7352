// EXT_meshopt_compression: every bufferView carrying the extension is decoded with
// meshoptimizer's decoders into a buffer of its own, and the view is pointed at it, so the rest
// of the loader reads it like any other view. The view's own `buffer` is the fallback the
// extension describes (often a buffer without data, marked `fallback: true`); its bytes are never
// needed. Every size is checked against the file and charged to the memory budget before the
// decoded bytes are allocated, and every mode, stride and filter meshoptimizer asserts on is
// refused here first, so a hostile stream can only produce a LoadError naming its JSON path.
// When the compressed buffer has no data and the extension is not required, the view's own
// buffer (the uncompressed fallback) is read, as the extension allows.
#include "gltf_internal.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <limits>

namespace cullkit::gltf_detail {

namespace {

constexpr const char* kMeshopt = "EXT_meshopt_compression";

/// The extension's `mode`.
enum class MeshoptMode { attributes, triangles, indices };
/// The extension's `filter`.
enum class MeshoptFilter { none, octahedral, quaternion, exponential };

/// The extension object of one bufferView, checked.
struct MeshoptView {
  std::size_t buffer{0};
  std::uint64_t byte_offset{0};
  std::uint64_t byte_length{0};
  std::uint64_t byte_stride{0};
  std::uint64_t count{0};
  MeshoptMode mode{MeshoptMode::attributes};
  MeshoptFilter filter{MeshoptFilter::none};
};

}  // namespace

std::uint64_t extension_uint(const tinygltf::Value& object, const char* key, bool required,
                             std::uint64_t fallback, const std::string& path, const LoadContext& ctx) {
  if (!object.Has(key)) {
    if (required) ctx.fail(path + "." + key, "required property is missing");
    return fallback;
  }
  const tinygltf::Value& v = object.Get(key);
  // tinygltf keeps integers that fit an int as INT and larger ones as REAL.
  if (v.IsInt()) {
    const int i = v.Get<int>();
    if (i < 0) ctx.fail(path + "." + key, "must be a non-negative integer, got " + std::to_string(i));
    return static_cast<std::uint64_t>(i);
  }
  if (v.IsReal()) {
    const double d = v.Get<double>();
    if (d >= 0.0 && d <= 9007199254740992.0 && d == static_cast<double>(static_cast<std::uint64_t>(d))) {
      return static_cast<std::uint64_t>(d);
    }
  }
  ctx.fail(path + "." + key, "must be a non-negative integer");
}

namespace {

/// Reads and checks the extension object of bufferView `i` against the rules of the extension
/// and meshoptimizer's preconditions.
MeshoptView parse_view(const tinygltf::Model& model, const tinygltf::Value& ext, const std::string& path,
                       const LoadContext& ctx) {
  if (!ext.IsObject()) ctx.fail(path, "expected an object");
  MeshoptView v;
  const std::uint64_t buffer = extension_uint(ext, "buffer", true, 0, path, ctx);
  if (buffer >= model.buffers.size()) {
    ctx.fail(path + ".buffer", "buffer " + std::to_string(buffer) + " does not exist (there are " +
                                   std::to_string(model.buffers.size()) + ")");
  }
  v.buffer = static_cast<std::size_t>(buffer);
  v.byte_offset = extension_uint(ext, "byteOffset", false, 0, path, ctx);
  v.byte_length = extension_uint(ext, "byteLength", true, 0, path, ctx);
  v.byte_stride = extension_uint(ext, "byteStride", true, 0, path, ctx);
  v.count = extension_uint(ext, "count", true, 0, path, ctx);
  if (v.count == 0) ctx.fail(path + ".count", "must be at least 1");
  const tinygltf::Value& mode = ext.Get("mode");
  if (!ext.Has("mode") || !mode.IsString()) ctx.fail(path + ".mode", "required string is missing");
  const std::string& m = mode.Get<std::string>();
  if (m == "ATTRIBUTES") {
    v.mode = MeshoptMode::attributes;
  } else if (m == "TRIANGLES") {
    v.mode = MeshoptMode::triangles;
  } else if (m == "INDICES") {
    v.mode = MeshoptMode::indices;
  } else {
    ctx.fail(path + ".mode", "unknown mode \"" + m + "\" (ATTRIBUTES, TRIANGLES or INDICES)");
  }
  if (ext.Has("filter")) {
    const tinygltf::Value& filter = ext.Get("filter");
    if (!filter.IsString()) ctx.fail(path + ".filter", "expected a string");
    const std::string& f = filter.Get<std::string>();
    if (f == "NONE") {
      v.filter = MeshoptFilter::none;
    } else if (f == "OCTAHEDRAL") {
      v.filter = MeshoptFilter::octahedral;
    } else if (f == "QUATERNION") {
      v.filter = MeshoptFilter::quaternion;
    } else if (f == "EXPONENTIAL") {
      v.filter = MeshoptFilter::exponential;
    } else {
      ctx.fail(path + ".filter",
               "unknown filter \"" + f + "\" (NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL)");
    }
  }
  const std::uint64_t s = v.byte_stride;
  if (v.mode == MeshoptMode::attributes) {
    if (s == 0 || s > 256 || s % 4 != 0) {
      ctx.fail(path + ".byteStride",
               "ATTRIBUTES needs a multiple of 4 in [4, 256], got " + std::to_string(s));
    }
  } else {
    if (s != 2 && s != 4) {
      ctx.fail(path + ".byteStride", m + " needs 2 or 4 (16- or 32-bit indices), got " + std::to_string(s));
    }
    if (v.filter != MeshoptFilter::none) ctx.fail(path + ".filter", "filters apply to ATTRIBUTES only");
  }
  if (v.mode == MeshoptMode::triangles && v.count % 3 != 0) {
    ctx.fail(path + ".count", "TRIANGLES needs a multiple of 3, got " + std::to_string(v.count));
  }
  if (v.filter == MeshoptFilter::octahedral && s != 4 && s != 8) {
    ctx.fail(path + ".byteStride", "the OCTAHEDRAL filter needs 4 or 8, got " + std::to_string(s));
  }
  if (v.filter == MeshoptFilter::quaternion && s != 8) {
    ctx.fail(path + ".byteStride", "the QUATERNION filter needs 8, got " + std::to_string(s));
  }
  return v;
}

}  // namespace

void decode_meshopt(tinygltf::Model& model, PreparedDocument& doc, LoadContext& ctx) {
  for (std::size_t i = 0; i < model.bufferViews.size(); ++i) {
    tinygltf::BufferView& view = model.bufferViews[i];
    const auto found = view.extensions.find(kMeshopt);
    if (found == view.extensions.end()) continue;
    const std::string path = json_path("bufferViews", i) + ".extensions." + kMeshopt;
    const MeshoptView v = parse_view(model, found->second, path, ctx);
    if (v.buffer < doc.buffer_missing.size() && doc.buffer_missing[v.buffer]) {
      // The compressed data is absent: an optional extension falls back to the view's own
      // (uncompressed) buffer when that one has data.
      const auto own = static_cast<std::size_t>(view.buffer);
      const bool required = std::find(model.extensionsRequired.begin(), model.extensionsRequired.end(),
                                      kMeshopt) != model.extensionsRequired.end();
      if (!required && view.buffer >= 0 && own < model.buffers.size() &&
          !(own < doc.buffer_missing.size() && doc.buffer_missing[own])) {
        ctx.warn(path, "the compressed buffer has no data; the uncompressed fallback is read");
        continue;
      }
      ctx.fail(path + ".buffer",
               "reads " + json_path("buffers", v.buffer) + ", which has no uri and hence no data");
    }
    const std::vector<unsigned char>& source = model.buffers[v.buffer].data;
    if (v.byte_offset > source.size() || v.byte_length > source.size() - v.byte_offset) {
      ctx.fail(path, "compressed range [" + std::to_string(v.byte_offset) + ", +" +
                         std::to_string(v.byte_length) + ") exceeds " + json_path("buffers", v.buffer) +
                         " of " + std::to_string(source.size()) + " bytes");
    }
    // count * byteStride: count is at most 2^53 and byteStride at most 256, so compare by division.
    if (v.count > view.byteLength / v.byte_stride) {
      ctx.fail(path + ".count", std::to_string(v.count) + " elements of " + std::to_string(v.byte_stride) +
                                    " bytes do not fit the bufferView's byteLength " +
                                    std::to_string(view.byteLength));
    }
    if (v.mode == MeshoptMode::attributes && view.byteStride != 0 &&
        static_cast<std::uint64_t>(view.byteStride) != v.byte_stride) {
      ctx.fail(path + ".byteStride",
               "differs from the bufferView's byteStride " + std::to_string(view.byteStride));
    }
    // The view keeps its byteLength (validation and accessors see the declared layout), so the
    // decoded buffer spans all of it; bytes past count * byteStride stay zero.
    ctx.charge(view.byteLength, path, "decoding " + std::to_string(v.count) + " compressed elements");
    tinygltf::Buffer out;
    out.data.assign(static_cast<std::size_t>(view.byteLength), 0);
    const unsigned char* in = source.data() + v.byte_offset;
    const auto in_size = static_cast<std::size_t>(v.byte_length);
    const auto count = static_cast<std::size_t>(v.count);
    const auto stride = static_cast<std::size_t>(v.byte_stride);
    int rc = 0;
    switch (v.mode) {
      case MeshoptMode::attributes:
        rc = meshopt_decodeVertexBuffer(out.data.data(), count, stride, in, in_size);
        break;
      case MeshoptMode::triangles:
        rc = meshopt_decodeIndexBuffer(out.data.data(), count, stride, in, in_size);
        break;
      case MeshoptMode::indices:
        rc = meshopt_decodeIndexSequence(out.data.data(), count, stride, in, in_size);
        break;
    }
    if (rc != 0) {
      ctx.fail(path,
               std::string("the compressed data does not decode (meshoptimizer error ") + std::to_string(rc) +
                   (rc == -1 ? ": unsupported stream version" : ": truncated or malformed stream") + ")");
    }
    switch (v.filter) {
      case MeshoptFilter::none:
        break;
      case MeshoptFilter::octahedral:
        meshopt_decodeFilterOct(out.data.data(), count, stride);
        break;
      case MeshoptFilter::quaternion:
        meshopt_decodeFilterQuat(out.data.data(), count, stride);
        break;
      case MeshoptFilter::exponential:
        meshopt_decodeFilterExp(out.data.data(), count, stride);
        break;
    }
    model.buffers.push_back(std::move(out));
    doc.buffer_missing.resize(model.buffers.size() - 1, false);
    doc.buffer_missing.push_back(false);
    doc.buffer_declared_length.resize(model.buffers.size() - 1, 0);
    doc.buffer_declared_length.push_back(view.byteLength);
    view.buffer = static_cast<int>(model.buffers.size() - 1);
    view.byteOffset = 0;
  }
}

}  // namespace cullkit::gltf_detail
