#pragma once
// The option values every subcommand shares, parsed strictly in one place: `--size`, `--cull`,
// `--structure`, `--camera` and whole numbers (`--seed`, `--count`, `--views`, `--frames`, ...).
// Every parser throws CLI::ValidationError naming the option and the reason, which the runners
// turn into a one-line "error: ..." and exit 2 (usage).
#include <cullkit/culling/culler.hpp>

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cullkit::cli {

/// Largest image side `--size` accepts (framebuffers and oracle images stay below 1 GiB).
inline constexpr int kMaxImageSide = 16384;
/// Largest absolute camera coordinate `--camera` accepts: beyond it, squared distances and the
/// fitted far plane leave float's range or its precision (documented in docs/cli.md).
inline constexpr float kMaxCameraCoordinate = 1e15f;
/// Smallest vertical field of view in degrees: below it the frustum's side planes are parallel
/// in float at the distances cameras see.
inline constexpr float kMinFovyDegrees = 0.01f;

/// Image size "WxH".
struct ImageSize {
  int width{0};   ///< Pixels.
  int height{0};  ///< Pixels.
};

/// Parses "WxH" with decimal digits only, 1 <= W, H <= kMaxImageSide (`option` names the flag).
[[nodiscard]] ImageSize parse_size(const std::string& text, const std::string& option = "--size");
/// Parses a whole decimal number in [min, max]: digits only (no sign, exponent or fraction).
[[nodiscard]] std::uint64_t parse_whole(const std::string& text, const std::string& option, std::uint64_t min,
                                        std::uint64_t max);
/// Parses one finite float (decimal or exponent notation) that float can hold.
[[nodiscard]] float parse_float(const std::string& text, const std::string& option, const std::string& what);

/// Parses STAGES: "all", "none", or a non-empty comma list of frustum,backface,portal,occlusion.
[[nodiscard]] CullStage parse_stages(const std::string& text);
/// Comma list of stage names in pipeline order ("none" for no stage).
[[nodiscard]] std::string stages_to_string(CullStage stages);
/// Parses "all" or a comma list of structure names (flat, graph, octree, quadtree, kdtree, bsp, bvh).
[[nodiscard]] std::vector<CullStructure> parse_structures(const std::string& text);
/// Parses exactly one structure name (`command` names the subcommand in the message).
[[nodiscard]] CullStructure parse_structure_name(const std::string& text, const std::string& command);

/// A camera given on the command line: eye=X,Y,Z:target=X,Y,Z[:up=X,Y,Z][:fovy=DEG].
struct CameraSpec {
  glm::vec3 eye{0.0f};                  ///< World position.
  glm::vec3 target{0.0f, 0.0f, -1.0f};  ///< Point looked at.
  glm::vec3 up{0.0f, 1.0f, 0.0f};       ///< Up hint.
  float fovy_degrees{60.0f};            ///< Vertical field of view.
};

/// Parses a camera spec; checks it is representable in float (coordinates within
/// kMaxCameraCoordinate, eye and target apart at float's resolution, fovy in
/// [kMinFovyDegrees, 180)) and that up is usable.
[[nodiscard]] CameraSpec parse_camera_spec(const std::string& text);

/// What `--camera` asked for: nothing (the command's default), an explicit spec, or one of the
/// scene file's own cameras by glTF camera index or by name.
struct CameraChoice {
  /// Which form was given.
  enum class Kind { default_view, spec, gltf_index, name };
  Kind kind{Kind::default_view};  ///< Form.
  CameraSpec spec;                ///< Kind::spec.
  std::size_t index{0};           ///< Kind::gltf_index: the glTF `cameras` array index.
  std::string name;               ///< Kind::name: camera (or its node's) name.
};

/// Parses `--camera`: "" (default), "gltf:N", "eye=...:target=...", or any other text as a name.
[[nodiscard]] CameraChoice parse_camera_choice(const std::string& text);

}  // namespace cullkit::cli
