#pragma once
// glTF animation, skins and morph targets as data a Scene carries, and the per-frame calls that
// play them (docs/animation.md).
//
// Frame model: play(scene, t) samples every channel at time t (seconds) and calls
// SceneGraph::set_local() only for nodes whose value changed, and stores morph weights;
// SceneGraph::update() then recomputes only the moved subtrees. refresh_deformed() recomputes the
// bounds of skinned meshes from their joints' world matrices (conservative, O(joints) per skin;
// the argument is in docs/animation.md) and, when asked, the deformed vertex positions (CPU
// skinning in double, for the oracle and the renderer). animate() does all of it.
//
// Deformed geometry: every skinned or morphed mesh instance owns a mesh of its own in
// Scene::meshes. A skinned instance sits on a root node with the identity transform (glTF ignores
// the skinned node's own transform), so its mesh bounds and positions are world-space; a
// morph-only instance stays on its node (mesh space). Morph bounds enclose every weight
// combination in the per-target range the file's animations can reach (set once at load).
#include <cullkit/scene/aabb.hpp>
#include <cullkit/scene/bounds.hpp>
#include <cullkit/scene/scene_graph.hpp>

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace cullkit {

struct Scene;

/// What a channel drives.
enum class AnimationPath : std::uint8_t {
  translation,  ///< LocalTransform::translation (VEC3).
  rotation,     ///< LocalTransform::rotation (VEC4 x, y, z, w; unit quaternion).
  scale,        ///< LocalTransform::scale (VEC3).
  weights,      ///< Morph target weights of the node's deformed mesh (one scalar per target).
};

/// How keyframes are interpolated (glTF animation.sampler.interpolation).
enum class Interpolation : std::uint8_t {
  linear,        ///< Linear; spherical-linear (shortest arc) for rotations.
  step,          ///< The value of the last keyframe at or before t.
  cubic_spline,  ///< Cubic Hermite with per-keyframe in/out tangents; rotations normalised after.
};

/// Keyframes of one sampler: times and values.
struct AnimationSampler {
  std::vector<float> times;  ///< Seconds, >= 0, strictly increasing, at least one.
  /// `components` floats per keyframe; cubic_spline stores in-tangent, value, out-tangent per
  /// keyframe (3 * components floats).
  std::vector<float> values;
  std::uint32_t components{0};                         ///< 3, 4 (rotation) or the target count.
  Interpolation interpolation{Interpolation::linear};  ///< Interpolation mode.
};

/// One channel: a sampler driving one property of one node.
struct AnimationChannel {
  std::uint32_t sampler{0};                        ///< Index into Animation::samplers.
  NodeId node{invalid_node};                       ///< Graph node driven.
  AnimationPath path{AnimationPath::translation};  ///< Property driven.
  std::uint32_t deformed{0xffffffffu};             ///< weights: index into SceneAnimation::deformed.
};

/// A glTF animation (a clip).
struct Animation {
  std::string name;                        ///< Name (may be empty).
  std::vector<AnimationSampler> samplers;  ///< Samplers.
  std::vector<AnimationChannel> channels;  ///< Channels (at most one per node and path).
  float start{0.0f};                       ///< Earliest keyframe time over the samplers (seconds).
  float end{0.0f};                         ///< Latest keyframe time over the samplers (seconds).
};

/// A skin: joints and their inverse bind matrices.
struct Skin {
  std::string name;                     ///< Name (may be empty).
  std::vector<NodeId> joints;           ///< Graph nodes of the joints.
  std::vector<glm::mat4> inverse_bind;  ///< One per joint (identity when the file gives none).
};

/// Deformation inputs of one primitive of a deformed mesh (vertex order of the Primitive).
struct DeformedPrimitive {
  std::vector<glm::vec3> base;        ///< Undeformed positions (mesh space).
  std::vector<glm::vec3> deltas;      ///< Morph target position deltas, target k of vertex v at [k * V + v].
  std::vector<std::uint32_t> joints;  ///< `influences` skin joint indices per vertex (empty: not skinned).
  std::vector<float> weights;         ///< `influences` weights per vertex, >= 0, summing to 1.
  std::uint32_t influences{0};        ///< Influences per vertex (4 per JOINTS_n/WEIGHTS_n set).
};

/// One skinned and/or morphed mesh instance.
struct DeformedMesh {
  NodeId node{invalid_node};      ///< Graph node carrying the deformed mesh.
  NodeId source{invalid_node};    ///< Graph node of the glTF node (weights channels target it).
  std::int32_t mesh{-1};          ///< Scene mesh this instance owns (positions rewritten per frame).
  std::int32_t source_mesh{-1};   ///< The file's mesh it shows (== mesh, or mesh is a copy of it).
  std::int32_t skin{-1};          ///< Index into SceneAnimation::skins, -1 when only morphed.
  std::uint32_t targets{0};       ///< Morph target count.
  std::vector<float> weights;     ///< Current morph weights (targets values).
  std::vector<float> weight_min;  ///< Per target: least weight the file can produce.
  std::vector<float> weight_max;  ///< Per target: largest weight the file can produce.
  std::vector<DeformedPrimitive> primitives;  ///< Per primitive of the mesh.
  /// Skinned: per skin joint, the mesh-space box of the vertices it influences (each vertex by its
  /// morph box); empty for joints that influence nothing.
  std::vector<Aabb> joint_boxes;
  Aabb morph_box;  ///< Mesh-space box of every vertex under every allowed weight combination.
};

/// Everything animated in a scene (empty for static scenes).
struct SceneAnimation {
  std::vector<Animation> animations;   ///< Clips.
  std::vector<Skin> skins;             ///< Skins referenced by deformed meshes.
  std::vector<DeformedMesh> deformed;  ///< Skinned or morphed instances.

  /// True when there is nothing to animate or deform.
  [[nodiscard]] bool empty() const noexcept { return animations.empty() && deformed.empty(); }
  /// Earliest keyframe over all animations (0 without animations), seconds.
  [[nodiscard]] float start_time() const noexcept;
  /// Latest keyframe over all animations (0 without animations), seconds.
  [[nodiscard]] float end_time() const noexcept;
};

/// Samples `s` at time t (seconds, clamped to the keyframe range) into out[0 .. components).
/// `rotation`: LINEAR is a shortest-arc slerp and CUBICSPLINE is normalised (glTF appendix C).
/// Computed in double. out.size() must be >= s.components.
void sample(const AnimationSampler& s, double t, bool rotation, std::span<float> out) noexcept;

/// Sets every channel of animation `clip` (-1: of every animation, in order) at time t: local
/// transforms via SceneGraph::set_local() (only where the value changed) and morph weights.
void play(Scene& scene, double t, int clip = -1);

/// Status of a frame's deformation.
enum class AnimateStatus : std::uint8_t {
  ok,          ///< Bounds (and positions) are current.
  not_finite,  ///< A joint matrix or deformed position is not finite: that mesh's bounds are empty.
};

/// Conservative world box of skinned instance `d` from its joints' current world matrices
/// (needs an updated graph): union over joints of joint_boxes[j] transformed by world(joint) *
/// inverse_bind[j], padded outward for float rounding. Empty when d is not skinned.
[[nodiscard]] Aabb skin_bounds(const SceneAnimation& animation, const DeformedMesh& d,
                               const SceneGraph& graph);

/// Skinned and morphed positions of `d` in double (world space when skinned, mesh space
/// otherwise), rounded to float, into out (the vertex count of primitive `primitive`).
void deform_positions(const SceneAnimation& animation, const DeformedMesh& d, const SceneGraph& graph,
                      std::size_t primitive, std::span<glm::vec3> out) noexcept;

/// After SceneGraph::update(): sets the skinned meshes' bounds from skin_bounds() and, when
/// `positions`, rewrites every deformed mesh's positions (and normals) in Scene::meshes. Call
/// SceneGraph::update() afterwards (skinned nodes are marked dirty).
[[nodiscard]] AnimateStatus refresh_deformed(Scene& scene, bool positions);

/// One frame: play(scene, t, clip), graph.update(), refresh_deformed(scene, positions),
/// graph.update().
[[nodiscard]] AnimateStatus animate(Scene& scene, double t, bool positions = true, int clip = -1);

/// Volumes of a deformed mesh's box: the box as AABB and OBB, the sphere through its corners.
[[nodiscard]] BoundingVolumes box_volumes(const Aabb& box) noexcept;

/// The box of every weighted sum base + sum_k w_k delta_k with w_k in [lo[k], hi[k]] (per axis,
/// per target the extreme corner): an exact enclosure of the vertex over the weight box.
[[nodiscard]] Aabb morph_vertex_box(const glm::vec3& base, std::span<const glm::vec3> deltas_of_vertex,
                                    std::span<const float> lo, std::span<const float> hi) noexcept;

/// The [min, max] a sampler's scalar component `c` can take over all t (LINEAR/STEP: the
/// keyframe range; CUBICSPLINE: per segment the values +- 4/27 of the tangents times the segment
/// length, which bounds the Hermite basis).
void sampler_range(const AnimationSampler& s, std::uint32_t c, float& lo, float& hi) noexcept;

}  // namespace cullkit
