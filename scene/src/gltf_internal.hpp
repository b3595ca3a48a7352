#pragma once
// Private to the glTF loader: the stages a file goes through and what they hand each other.
//   1. gltf_container.cpp: read the bytes (bounded), split a GLB into its JSON and BIN chunks.
//   2. gltf_prepare.cpp:   parse the JSON (BOM, nesting depth), check it against the schema
//                          tables (gltf_schema_table.cpp, interpreted by gltf_schema_check.cpp),
//                          check URIs (gltf_uri.cpp), and rewrite what tinygltf would refuse in
//                          files the specification accepts (see PreparedDocument).
//   3. gltf_document.cpp:  tinygltf parses the prepared document (images accepted, not decoded).
//   3b. gltf_meshopt.cpp, gltf_draco.cpp: compressed bufferViews and primitives decoded into
//                          plain buffers (EXT_meshopt_compression, KHR_draco_mesh_compression).
//   4. gltf_validate.cpp:  references, byte ranges, strides, formats and the node forest.
//   5. gltf_accessor.cpp:  typed, bounds-checked reads of accessor data.
//   6. gltf_loader.cpp:    meshes, nodes, cameras, instancing into a Scene;
//      gltf_extras.cpp:    cullkit cells and portals from node extras (docs/portals.md);
//      gltf_animation.cpp: skins, morph targets and animations (docs/animation.md).
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 reports false -Wrestrict errors inside std::string's operator+ at -O3 (GCC bug 105329);
// this header comes first in every loader file, before <string>.
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace cullkit::gltf_detail {

/// The memory budget of one load (docs/gltf.md, "Safe loading"): every allocation whose size
/// the file decides is charged here before it is made.
struct MemoryBudget {
  std::uint64_t input_bytes{0};  ///< The file plus its external buffers, as far as known.
  std::uint64_t charged{0};      ///< Bytes charged so far.
  /// The budget for the current input_bytes under `options` (UINT64_MAX when unlimited).
  [[nodiscard]] std::uint64_t limit(const GltfLoadOptions& options) const noexcept;
};

/// Where errors and warnings of one load go.
struct LoadContext {
  std::string name;                   ///< File name used in every message.
  GltfLoadOptions options;            ///< Limits.
  std::vector<std::string> warnings;  ///< Collected warnings (moved into Scene::warnings).
  std::filesystem::path base_dir;     ///< Folder relative URIs resolve in (the scene's folder).
  MemoryBudget budget;                ///< Memory charged so far.
  bool json_parse_charged{false};     ///< The JSON parse was charged before the file was read.

  /// Charges `bytes` for `what` before it is allocated; throws LoadError at `json_path` naming
  /// the budget when it would be exceeded. Reports the total to options.charged_bytes.
  void charge(std::uint64_t bytes, const std::string& json_path, const std::string& what);
  /// True when `bytes` more would stay within the budget (for optional work such as checks).
  [[nodiscard]] bool affordable(std::uint64_t bytes) const noexcept {
    const std::uint64_t limit = budget.limit(options);
    return bytes <= limit && budget.charged <= limit - bytes;
  }
  /// Counts `bytes` more input (an external buffer): the budget grows with it.
  void add_input(std::uint64_t bytes) noexcept { budget.input_bytes += bytes; }

  /// Throws LoadError(name, json_path, reason).
  [[noreturn]] void fail(std::string json_path, std::string reason) const {
    throw LoadError(name, std::move(json_path), std::move(reason));
  }
  /// Records a warning "PATH: text" (or just text when the path is empty).
  void warn(const std::string& json_path, const std::string& text) {
    if (warnings.size() >= kMaxWarnings) return;
    warnings.push_back(json_path.empty() ? text : json_path + ": " + text);
    if (warnings.size() == kMaxWarnings) warnings.emplace_back("further warnings suppressed");
  }
  /// Warnings beyond this many are dropped (a hostile file must not grow them without bound).
  static constexpr std::size_t kMaxWarnings = 256;
};

/// "collection[index]".
[[nodiscard]] inline std::string json_path(std::string_view collection, std::size_t index) {
  std::string p(collection);
  p += '[';
  p += std::to_string(index);
  p += ']';
  return p;
}

/// The two chunks of a GLB container.
struct GlbChunks {
  std::string_view json;               ///< JSON chunk text.
  std::span<const unsigned char> bin;  ///< BIN chunk (empty span when absent).
  bool has_bin{false};                 ///< Whether a BIN chunk exists.
};

/// True when the bytes start with the GLB magic "glTF".
[[nodiscard]] bool is_glb(std::span<const unsigned char> bytes) noexcept;
/// Validates a GLB container (header, lengths, chunk order and alignment); throws LoadError.
[[nodiscard]] GlbChunks parse_glb(std::span<const unsigned char> bytes, LoadContext& ctx);
/// Reads a whole regular file of at most `max_bytes`; throws LoadError naming `ctx.name`.
[[nodiscard]] std::vector<unsigned char> read_file_bounded(const std::filesystem::path& file,
                                                           std::uint64_t max_bytes, const LoadContext& ctx);

/// The JSON after strict checks, possibly rewritten for tinygltf, and what the rewrites hid.
struct PreparedDocument {
  std::string json_text;               ///< JSON handed to tinygltf.
  bool binary{false};                  ///< Came from a GLB (buffer 0 may be the BIN chunk).
  std::span<const unsigned char> bin;  ///< The GLB BIN chunk.
  bool has_bin{false};                 ///< Whether the GLB had a BIN chunk.
  /// Per buffer: true when the file gives no data for it (no uri outside a GLB's first buffer).
  /// tinygltf refuses such buffers, so they are replaced by a 4-byte stand-in; reading them fails.
  std::vector<bool> buffer_missing;
  /// Declared byteLength of every buffer (used for range checks of missing buffers).
  std::vector<std::uint64_t> buffer_declared_length;
  /// (mesh, primitive) -> index accessor that has no bufferView (all zeros, maybe sparse). The
  /// spec allows it but tinygltf refuses it, so the reference is removed before tinygltf and
  /// restored from here.
  std::map<std::pair<int, int>, int> detached_indices;
  /// Per accessor: why it cannot be read (an unknown componentType, type or sparse index type;
  /// empty when readable). tinygltf refuses such accessors, so they reach it as inert stand-ins;
  /// reading one is an error.
  std::vector<std::string> unreadable_accessors;
  /// Per camera: true when its type is unknown (a stand-in reaches tinygltf; the camera is skipped).
  std::vector<bool> unknown_cameras;

  /// Why accessor `i` cannot be read, or nullptr when it can.
  [[nodiscard]] const std::string* unreadable(int i) const noexcept {
    const auto k = static_cast<std::size_t>(i);
    return i >= 0 && k < unreadable_accessors.size() && !unreadable_accessors[k].empty()
               ? &unreadable_accessors[k]
               : nullptr;
  }
};

/// Checks the document against the schema tables (include/cullkit/scene/gltf_schema.hpp): throws
/// LoadError at the JSON path of the first error, warns about the rest. An integral number
/// written as a double where an integer belongs is rewritten as an integer; returns true then.
[[nodiscard]] bool check_schema(nlohmann::json& root, LoadContext& ctx);
/// True when `value` is a known value of the enumeration of `object`.`property` (or it has none).
[[nodiscard]] bool schema_enum_known(std::string_view object, std::string_view property,
                                     const nlohmann::json& value);

/// Bytes charged per byte of JSON text for parsing it (our nlohmann DOM and tinygltf's).
inline constexpr std::uint64_t kJsonParseBytesPerByte = 2;
/// Bytes charged per graph node the file creates (the SceneGraph's per-node arrays).
inline constexpr std::uint64_t kNodeBytes = 256;
/// Bytes charged per instanced triangle (each mesh node times its mesh's triangles): an index
/// triple, the least any consumer of the flattened scene (culler, oracle) holds per triangle.
inline constexpr std::uint64_t kInstancedTriangleBytes = 12;

/// Resolves a (not data:) URI of the file: percent-decoded as tinygltf does, then inside
/// ctx.base_dir unless ctx.options.allow_outside_uris. Returns the resolved path, or nullopt
/// with `why` set when the URI leaves the folder (absolute, `..`, or a symlink leading out).
[[nodiscard]] std::optional<std::filesystem::path> resolve_uri(const std::string& uri, const LoadContext& ctx,
                                                               std::string& why);
/// True when the bytes start with the PNG or JPEG signature.
[[nodiscard]] bool is_png_or_jpeg(const unsigned char* bytes, std::size_t size) noexcept;
/// True when `file` (resolved: symlinks followed as far as they exist) lies inside `folder`.
[[nodiscard]] bool inside_folder(const std::filesystem::path& file, const std::filesystem::path& folder);
/// Checks every buffer and image URI against the folder rule and charges data: URIs' decoded
/// sizes and external buffers against the budget, before tinygltf opens or decodes anything.
/// A buffer outside is a LoadError. External images are never handed to tinygltf: one inside
/// has its first bytes checked (PNG/JPEG, else a warning), one outside is not opened (a warning
/// that does not depend on the file's existence); both become an 8-byte stand-in. Returns true
/// when the JSON changed.
[[nodiscard]] bool check_uris(nlohmann::json& root, LoadContext& ctx);

/// A data: URI split per RFC 2397 (the payload still encoded).
struct DataUri {
  std::string media_type;    ///< Lower-case "type/subtype" ("text/plain" when omitted).
  bool base64{false};        ///< ";base64" given.
  std::string_view payload;  ///< Everything after the first comma.
};
/// True when `uri` has the data: scheme (case-insensitive).
[[nodiscard]] bool is_data_uri(std::string_view uri) noexcept;
/// Splits a data: URI; nullopt when it is malformed (no comma, a bad media type or parameter).
[[nodiscard]] std::optional<DataUri> parse_data_uri(std::string_view uri);
/// Validates and decodes the payload (percent escapes, then base64 when declared) into `out`
/// (may be null to validate only); `decoded` receives the byte count. False when malformed.
[[nodiscard]] bool decode_data_uri(const DataUri& uri, std::vector<unsigned char>* out, std::size_t& decoded);
/// True when tinygltf decodes `uri` correctly as it is (its canonical base64 buffer prefixes).
[[nodiscard]] bool tinygltf_reads_as_is(std::string_view uri) noexcept;
/// `bytes` as "data:application/octet-stream;base64,...".
[[nodiscard]] std::string base64_data_uri(std::span<const unsigned char> bytes);

/// JSON nesting deeper than this is refused (tinygltf converts extras recursively).
inline constexpr int kMaxJsonDepth = 64;

/// Parses and checks the JSON text; throws LoadError with the JSON path of the first problem.
[[nodiscard]] PreparedDocument prepare_document(std::string_view json_text, bool binary, const GlbChunks* glb,
                                                LoadContext& ctx);

/// Runs tinygltf on the prepared document; `base_dir` resolves relative URIs. Throws LoadError.
[[nodiscard]] tinygltf::Model parse_with_tinygltf(const PreparedDocument& doc,
                                                  const std::filesystem::path& base_dir, LoadContext& ctx);

/// The byte length of buffer `i` as the file declares it (data may be missing).
[[nodiscard]] std::uint64_t buffer_length(const tinygltf::Model& model, const PreparedDocument& doc,
                                          std::size_t i) noexcept;

/// A non-negative integer property `key` of an extension object (`fallback` when absent and not
/// `required`); throws LoadError at `path`.key when missing, negative or not an integer.
[[nodiscard]] std::uint64_t extension_uint(const tinygltf::Value& object, const char* key, bool required,
                                           std::uint64_t fallback, const std::string& path,
                                           const LoadContext& ctx);
/// EXT_meshopt_compression: decodes every compressed bufferView into a buffer of its own and
/// points the view at it (gltf_meshopt.cpp). Runs before validate_model(); throws LoadError.
void decode_meshopt(tinygltf::Model& model, PreparedDocument& doc, LoadContext& ctx);
/// KHR_draco_mesh_compression: decodes every compressed primitive and fills its accessors from
/// the decoded mesh (gltf_draco.cpp). Runs before validate_model(); throws LoadError.
void decode_draco(tinygltf::Model& model, PreparedDocument& doc, LoadContext& ctx);

/// Checks every reference, byte range, stride, format and the node forest; throws LoadError.
/// Sanitisable value problems become warnings (see docs/gltf.md).
void validate_model(const tinygltf::Model& model, const PreparedDocument& doc, LoadContext& ctx);

/// Size in bytes of one component, 0 for an unknown component type.
[[nodiscard]] std::uint32_t component_size(int component_type) noexcept;
/// Components per element (SCALAR 1 ... MAT4 16), 0 for an unknown type.
[[nodiscard]] std::uint32_t component_count(int type) noexcept;
/// Bytes of one element including the column padding of small-component matrices; 0 if unknown.
[[nodiscard]] std::uint32_t element_size(int component_type, int type) noexcept;

/// Bounds-checked typed reads of accessors (validate_model() must have run).
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, const PreparedDocument& doc, LoadContext& ctx)
      : model_(model), doc_(doc), ctx_(ctx) {}
  /// Reads accessor `index` as floats (normalised integers mapped per the glTF rules, others
  /// converted), `components` per element; `path` names the reference in errors.
  [[nodiscard]] std::vector<float> read_floats(int index, std::uint32_t components,
                                               const std::string& path) const;
  /// Reads a SCALAR unsigned-integer accessor (indices, sparse-aware) as 32-bit values.
  [[nodiscard]] std::vector<std::uint32_t> read_uints(int index, const std::string& path) const;
  /// Reads any accessor's components as stored (integers not normalised), for min/max checks.
  [[nodiscard]] std::vector<double> read_raw(int index, const std::string& path) const;
  /// Reads any integer accessor's components as 32-bit values (JOINTS_n and friends).
  [[nodiscard]] std::vector<std::uint32_t> read_integer_components(int index, const std::string& path) const;

 private:
  template <typename Out, typename Convert>
  std::vector<Out> read(int index, const std::string& path, Convert convert) const;

  const tinygltf::Model& model_;
  const PreparedDocument& doc_;
  LoadContext& ctx_;
};

/// True when the node's extras mark it as a portal (its mesh is the portal polygon, not geometry).
[[nodiscard]] bool is_portal_node(const tinygltf::Node& node);

/// Fills scene.cells and scene.portals from node extras; `node_ids[g]` is the SceneGraph node of
/// glTF node g (invalid_node when not instanced). Needs an updated graph. Throws LoadError.
void parse_cells_and_portals(const tinygltf::Model& model, std::span<const NodeId> node_ids, Scene& scene,
                             LoadContext& ctx);

/// True when the loader turns the primitive into a Primitive (triangles with a POSITION).
[[nodiscard]] bool primitive_kept(const tinygltf::Primitive& prim);
/// Reads skins, morph targets and animations into scene.animation once the nodes are built
/// (`node_ids[g]` = graph node of glTF node g): skinned instances move onto identity root nodes,
/// deformed instances get meshes of their own. Throws LoadError naming the JSON path.
void build_animation(const tinygltf::Model& model, const AccessorReader& reader, LoadContext& ctx,
                     std::span<const NodeId> node_ids, Scene& scene);
/// After the graph update: the deformed meshes' rest-pose bounds and positions. Throws LoadError.
void finish_animation(LoadContext& ctx, Scene& scene);

}  // namespace cullkit::gltf_detail
