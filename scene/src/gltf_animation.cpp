// glTF skins, morph targets and animations into Scene::animation (docs/animation.md). Runs after
// the nodes are built: skinned instances move onto identity root nodes with a mesh of their own,
// morphed instances get a mesh of their own, channels are resolved to graph nodes, and the
// conservative per-vertex morph boxes and per-joint boxes are computed once.
#include "gltf_internal.hpp"

#include <cullkit/scene/animation.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace cullkit::gltf_detail {

bool primitive_kept(const tinygltf::Primitive& prim) {
  return prim.mode >= TINYGLTF_MODE_TRIANGLES && prim.attributes.count("POSITION") != 0;
}

namespace {

constexpr const char* kInstancing = "EXT_mesh_gpu_instancing";
constexpr std::uint32_t kNone = 0xffffffffu;

bool finite_all(std::span<const float> v, std::size_t& bad) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      bad = i;
      return false;
    }
  }
  return true;
}

class AnimationBuilder {
 public:
  AnimationBuilder(const tinygltf::Model& model, const AccessorReader& reader, LoadContext& ctx,
                   std::span<const NodeId> node_ids, Scene& scene)
      : m_(model), reader_(reader), ctx_(ctx), node_ids_(node_ids), scene_(scene) {}

  void build() {
    collect_deformables();
    if (!plans_.empty()) {
      for (Plan& p : plans_) read_deformable(p);
    }
    read_animations();
    for (DeformedMesh& d : scene_.animation.deformed) compute_boxes(d);
    wire_graph();
  }

 private:
  struct Plan {
    int gltf_node{-1};
    std::size_t deformed{0};  // index into scene.animation.deformed
  };

  /// Charges `count` values of `bytes` each before they are allocated.
  void charge(std::uint64_t count, std::uint64_t bytes, const std::string& path, const char* what) {
    ctx_.charge(count * bytes, path, what);
  }

  bool mesh_has_targets(int mesh) const {
    for (const tinygltf::Primitive& p : m_.meshes[static_cast<std::size_t>(mesh)].primitives) {
      if (primitive_kept(p) && !p.targets.empty()) return true;
    }
    return false;
  }

  /// Which instantiated nodes are skinned or morphed; skins they use are read here.
  void collect_deformables() {
    std::vector<std::uint32_t> static_users(m_.meshes.size(), 0);
    std::vector<int> deformable_nodes;
    for (std::size_t g = 0; g < m_.nodes.size(); ++g) {
      const tinygltf::Node& node = m_.nodes[g];
      if (node.mesh < 0 || node_ids_[g] == invalid_node || is_portal_node(node)) continue;
      const bool instanced = node.extensions.count(kInstancing) != 0;
      const std::string path = json_path("nodes", g);
      if (instanced) {
        if (node.skin >= 0) ctx_.warn(path, "skin on an EXT_mesh_gpu_instancing node ignored");
        ++static_users[static_cast<std::size_t>(node.mesh)];
        continue;
      }
      if (node.skin >= 0 || mesh_has_targets(node.mesh)) {
        deformable_nodes.push_back(static_cast<int>(g));
      } else {
        ++static_users[static_cast<std::size_t>(node.mesh)];
      }
    }
    std::vector<bool> taken(m_.meshes.size(), false);
    std::map<int, std::int32_t> skin_index;
    for (const int g : deformable_nodes) {
      const tinygltf::Node& node = m_.nodes[static_cast<std::size_t>(g)];
      const auto m = static_cast<std::size_t>(node.mesh);
      DeformedMesh d;
      d.source = node_ids_[static_cast<std::size_t>(g)];
      d.source_mesh = static_cast<std::int32_t>(m);
      // The first deformed user of a mesh no static node shows takes the mesh itself; others copy.
      if (static_users[m] == 0 && !taken[m]) {
        taken[m] = true;
        d.mesh = static_cast<std::int32_t>(m);
      } else {
        const Mesh& src = scene_.meshes[m];
        charge(src.vertex_count(), 2 * sizeof(glm::vec3) + 8, json_path("nodes", static_cast<std::size_t>(g)),
               "a deformed copy of the node's mesh");
        charge(src.triangle_count(), 3 * sizeof(std::uint32_t),
               json_path("nodes", static_cast<std::size_t>(g)), "a deformed copy of the node's mesh");
        Mesh copy = src;
        d.mesh = scene_.add_mesh(std::move(copy));
      }
      // Deformation can fold a closed surface inside out: never backface culled (docs/animation.md).
      // Nor is it self-occluding (Primitive::solid): its rest-pose normal cones do not hold.
      for (Primitive& p : scene_.meshes[static_cast<std::size_t>(d.mesh)].primitives) {
        p.backface_safe = false;
        p.solid = false;
      }
      if (node.skin >= 0) {
        const auto it = skin_index.find(node.skin);
        if (it != skin_index.end()) {
          d.skin = it->second;
        } else {
          d.skin = read_skin(node.skin);
          skin_index.emplace(node.skin, d.skin);
        }
      }
      plans_.push_back({g, scene_.animation.deformed.size()});
      scene_.animation.deformed.push_back(std::move(d));
    }
  }

  std::int32_t read_skin(int s) {
    const tinygltf::Skin& src = m_.skins[static_cast<std::size_t>(s)];
    const std::string path = json_path("skins", static_cast<std::size_t>(s));
    Skin skin;
    skin.name = src.name;
    if (src.joints.empty()) ctx_.fail(path + ".joints", "a skin needs at least one joint");
    charge(src.joints.size(), sizeof(NodeId) + sizeof(glm::mat4), path, "the skin's joints");
    for (std::size_t j = 0; j < src.joints.size(); ++j) {
      const int g = src.joints[j];
      if (g < 0 || static_cast<std::size_t>(g) >= node_ids_.size() ||
          node_ids_[static_cast<std::size_t>(g)] == invalid_node) {
        ctx_.fail(path + "." + json_path("joints", j),
                  "joint node " + std::to_string(g) + " is not part of the loaded scene");
      }
      skin.joints.push_back(node_ids_[static_cast<std::size_t>(g)]);
    }
    skin.inverse_bind.assign(src.joints.size(), glm::mat4(1.0f));
    if (src.inverseBindMatrices >= 0) {
      const std::string ip = path + ".inverseBindMatrices";
      const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(src.inverseBindMatrices)];
      if (a.type != TINYGLTF_TYPE_MAT4 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        ctx_.fail(ip, "expected a MAT4 FLOAT accessor");
      }
      if (a.count < src.joints.size()) {
        ctx_.fail(ip,
                  std::to_string(a.count) + " matrices for " + std::to_string(src.joints.size()) + " joints");
      }
      charge(a.count, 16 * sizeof(float), ip, "the inverse bind matrices");
      const std::vector<float> v = reader_.read_floats(src.inverseBindMatrices, 16, ip);
      std::size_t bad = 0;
      if (!finite_all(v, bad)) ctx_.fail(ip, "matrix " + std::to_string(bad / 16) + " is NaN or infinite");
      for (std::size_t j = 0; j < src.joints.size(); ++j) {
        glm::mat4 mat;
        for (int c = 0; c < 4; ++c) {
          for (int r = 0; r < 4; ++r) mat[c][r] = v[16 * j + static_cast<std::size_t>(4 * c + r)];
        }
        if (mat[0][3] != 0.0f || mat[1][3] != 0.0f || mat[2][3] != 0.0f || mat[3][3] != 1.0f) {
          ctx_.warn(ip, "matrix " + std::to_string(j) + " is not affine; last row reset");
          mat[0][3] = mat[1][3] = mat[2][3] = 0.0f;
          mat[3][3] = 1.0f;
        }
        skin.inverse_bind[j] = mat;
      }
    }
    scene_.animation.skins.push_back(std::move(skin));
    return static_cast<std::int32_t>(scene_.animation.skins.size() - 1);
  }

  /// Morph deltas, joints and weights of every kept primitive of a deformed node's mesh.
  void read_deformable(const Plan& plan) {
    DeformedMesh& d = scene_.animation.deformed[plan.deformed];
    const tinygltf::Node& node = m_.nodes[static_cast<std::size_t>(plan.gltf_node)];
    const auto mi = static_cast<std::size_t>(node.mesh);
    const tinygltf::Mesh& mesh = m_.meshes[mi];
    const Mesh& built = scene_.meshes[mi];  // bind positions as read by the loader
    const std::string node_path = json_path("nodes", static_cast<std::size_t>(plan.gltf_node));
    std::size_t kept = 0;
    bool first = true;
    const std::size_t skin_joints =
        d.skin >= 0 ? scene_.animation.skins[static_cast<std::size_t>(d.skin)].joints.size() : 0;
    for (std::size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const tinygltf::Primitive& prim = mesh.primitives[pi];
      if (!primitive_kept(prim)) continue;
      const std::string path = json_path("meshes", mi) + "." + json_path("primitives", pi);
      if (kept >= built.primitives.size()) ctx_.fail(path, "internal: primitive mapping");
      DeformedPrimitive dp;
      dp.base = built.primitives[kept++].positions;
      const std::size_t verts = dp.base.size();
      const auto targets = static_cast<std::uint32_t>(prim.targets.size());
      if (first) {
        d.targets = targets;
        first = false;
      } else if (targets != d.targets) {
        ctx_.fail(path + ".targets", std::to_string(targets) +
                                         " morph targets, but an earlier primitive of the "
                                         "mesh has " +
                                         std::to_string(d.targets) + " (they must match)");
      }
      charge(static_cast<std::uint64_t>(targets) * verts, sizeof(glm::vec3), path + ".targets",
             "morph deltas");
      dp.deltas.assign(static_cast<std::size_t>(targets) * verts, glm::vec3(0.0f));
      for (std::size_t k = 0; k < targets; ++k) {
        const auto it = prim.targets[k].find("POSITION");
        if (it == prim.targets[k].end()) continue;  // this target moves no position
        const std::string tp = path + "." + json_path("targets", k) + ".POSITION";
        if (m_.accessors[static_cast<std::size_t>(it->second)].count != verts) {
          ctx_.fail(tp, std::to_string(m_.accessors[static_cast<std::size_t>(it->second)].count) +
                            " deltas for " + std::to_string(verts) + " vertices");
        }
        const std::vector<float> v = reader_.read_floats(it->second, 3, tp);
        std::size_t bad = 0;
        if (!finite_all(v, bad)) ctx_.fail(tp, "delta " + std::to_string(bad / 3) + " is NaN or infinite");
        for (std::size_t i = 0; i < verts; ++i)
          dp.deltas[k * verts + i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
      }
      if (d.skin >= 0) read_influences(prim, path, verts, skin_joints, dp);
      d.primitives.push_back(std::move(dp));
    }
    // Default weights: the node's, else the mesh's, else zeros (glTF 2.0, 3.7.2.2).
    d.weights.assign(d.targets, 0.0f);
    const std::vector<double>* given = !node.weights.empty() ? &node.weights : &mesh.weights;
    const std::string wp =
        !node.weights.empty() ? node_path + ".weights" : json_path("meshes", mi) + ".weights";
    if (!given->empty()) {
      if (given->size() != d.targets) {
        ctx_.warn(wp, std::to_string(given->size()) + " weights for " + std::to_string(d.targets) +
                          " morph targets; zeros used");
      } else {
        for (std::size_t k = 0; k < d.targets; ++k) {
          const auto w = static_cast<float>((*given)[k]);
          if (!std::isfinite(w)) ctx_.fail(wp, "weight " + std::to_string(k) + " is NaN or infinite");
          d.weights[k] = w;
        }
      }
    }
    d.weight_min = d.weights;
    d.weight_max = d.weights;
  }

  void read_influences(const tinygltf::Primitive& prim, const std::string& path, std::size_t verts,
                       std::size_t skin_joints, DeformedPrimitive& dp) {
    std::size_t sets = 0;
    while (prim.attributes.count("JOINTS_" + std::to_string(sets)) != 0 ||
           prim.attributes.count("WEIGHTS_" + std::to_string(sets)) != 0) {
      ++sets;
    }
    if (sets == 0) ctx_.fail(path + ".attributes", "a skinned mesh's primitive needs JOINTS_0 and WEIGHTS_0");
    dp.influences = static_cast<std::uint32_t>(4 * sets);
    charge(verts * dp.influences, sizeof(std::uint32_t) + sizeof(float), path + ".attributes",
           "skin influences");
    dp.joints.assign(verts * dp.influences, 0);
    dp.weights.assign(verts * dp.influences, 0.0f);
    for (std::size_t s = 0; s < sets; ++s) {
      const std::string jn = "JOINTS_" + std::to_string(s), wn = "WEIGHTS_" + std::to_string(s);
      const auto ji = prim.attributes.find(jn), wi = prim.attributes.find(wn);
      const std::string jp = path + ".attributes." + jn, wpath = path + ".attributes." + wn;
      if (ji == prim.attributes.end()) ctx_.fail(jp, "missing (" + wn + " is given)");
      if (wi == prim.attributes.end()) ctx_.fail(wpath, "missing (" + jn + " is given)");
      for (const auto& [p, acc] : {std::pair{jp, ji->second}, std::pair{wpath, wi->second}}) {
        const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(acc)];
        if (a.type != TINYGLTF_TYPE_VEC4) ctx_.fail(p, "expected a VEC4 accessor");
        if (a.count != verts) {
          ctx_.fail(p, std::to_string(a.count) + " elements for " + std::to_string(verts) + " vertices");
        }
      }
      const std::vector<std::uint32_t> j = reader_.read_integer_components(ji->second, jp);
      const std::vector<float> w = reader_.read_floats(wi->second, 4, wpath);
      for (std::size_t v = 0; v < verts; ++v) {
        for (std::size_t c = 0; c < 4; ++c) {
          const std::uint32_t joint = j[4 * v + c];
          const float weight = w[4 * v + c];
          if (!std::isfinite(weight)) {
            ctx_.fail(wpath, "weight " + std::to_string(c) + " of vertex " + std::to_string(v) +
                                 " is NaN or infinite");
          }
          if (weight < 0.0f) {
            ctx_.fail(wpath,
                      "weight " + std::to_string(c) + " of vertex " + std::to_string(v) + " is negative");
          }
          if (weight > 0.0f && joint >= skin_joints) {
            ctx_.fail(jp, "joint index " + std::to_string(joint) + " of vertex " + std::to_string(v) +
                              " >= the skin's " + std::to_string(skin_joints) + " joints");
          }
          dp.joints[v * dp.influences + 4 * s + c] = joint < skin_joints ? joint : 0;
          dp.weights[v * dp.influences + 4 * s + c] = weight;
        }
      }
    }
    // Weights must sum to one (glTF 2.0, 3.7.3.3); renderers normalise, and so do we, so that
    // every skinned vertex is a convex combination of its joints' images.
    std::size_t off = 0, zero = 0;
    for (std::size_t v = 0; v < verts; ++v) {
      float* w = &dp.weights[v * dp.influences];
      double sum = 0.0;
      for (std::uint32_t i = 0; i < dp.influences; ++i) sum += w[i];
      if (sum <= 0.0) {
        ++zero;
        w[0] = 1.0f;  // all-zero weights: bound rigidly to its first joint (as three.js does)
        continue;
      }
      if (std::abs(sum - 1.0) > 2e-3) ++off;
      for (std::uint32_t i = 0; i < dp.influences; ++i) w[i] = static_cast<float>(w[i] / sum);
    }
    if (off > 0)
      ctx_.warn(path + ".attributes.WEIGHTS_0",
                std::to_string(off) + " vertices' weights do not sum to 1; normalised");
    if (zero > 0) {
      ctx_.warn(path + ".attributes.WEIGHTS_0",
                std::to_string(zero) + " vertices have only zero weights; bound to their first joint");
    }
  }

  static bool parse_interpolation(const std::string& s, Interpolation& out) {
    if (s.empty() || s == "LINEAR") {
      out = Interpolation::linear;
    } else if (s == "STEP") {
      out = Interpolation::step;
    } else if (s == "CUBICSPLINE") {
      out = Interpolation::cubic_spline;
    } else {
      return false;
    }
    return true;
  }

  /// Keyframe times of a sampler: SCALAR FLOAT, finite, >= 0, strictly increasing.
  std::vector<float> read_times(int accessor, const std::string& path) {
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(accessor)];
    if (a.type != TINYGLTF_TYPE_SCALAR || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      ctx_.fail(path, "keyframe times must be a SCALAR FLOAT accessor");
    }
    if (a.count == 0) ctx_.fail(path, "no keyframes");
    charge(a.count, sizeof(float), path, "keyframe times");
    std::vector<float> t = reader_.read_floats(accessor, 1, path);
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (!std::isfinite(t[k])) ctx_.fail(path, "time " + std::to_string(k) + " is NaN or infinite");
      if (t[k] < 0.0f)
        ctx_.fail(path, "time " + std::to_string(k) + " is negative (" + std::to_string(t[k]) + ")");
      if (k > 0 && !(t[k] > t[k - 1])) {
        ctx_.fail(path, "times are not strictly increasing: time " + std::to_string(k) + " = " +
                            std::to_string(t[k]) + " after " + std::to_string(t[k - 1]));
      }
    }
    return t;
  }

  void read_animations() {
    for (std::size_t ai = 0; ai < m_.animations.size(); ++ai) {
      const tinygltf::Animation& src = m_.animations[ai];
      const std::string ap = json_path("animations", ai);
      Animation anim;
      anim.name = src.name;
      // Per glTF sampler: index into anim.samplers once read (kNone before).
      std::vector<std::uint32_t> sampler_slot(src.samplers.size(), kNone);
      std::vector<std::pair<NodeId, AnimationPath>> seen;
      bool any_time = false;
      for (std::size_t ci = 0; ci < src.channels.size(); ++ci) {
        const tinygltf::AnimationChannel& ch = src.channels[ci];
        const std::string cp = ap + "." + json_path("channels", ci);
        if (ch.target_node < 0) continue;  // the target is defined by an extension
        AnimationPath path;
        if (ch.target_path == "translation") {
          path = AnimationPath::translation;
        } else if (ch.target_path == "rotation") {
          path = AnimationPath::rotation;
        } else if (ch.target_path == "scale") {
          path = AnimationPath::scale;
        } else if (ch.target_path == "weights") {
          path = AnimationPath::weights;
        } else {
          ctx_.warn(cp + ".target.path", "unknown path \"" + ch.target_path + "\"; channel skipped");
          continue;
        }
        const auto g = static_cast<std::size_t>(ch.target_node);
        if (node_ids_[g] == invalid_node) {
          ctx_.warn(cp + ".target.node",
                    "node " + std::to_string(g) + " is not in the loaded scene; channel skipped");
          continue;
        }
        const NodeId node = node_ids_[g];
        if (std::find(seen.begin(), seen.end(), std::pair{node, path}) != seen.end()) {
          ctx_.fail(cp + ".target", "node " + std::to_string(g) + " path \"" + ch.target_path +
                                        "\" is already animated by another channel of this animation");
        }
        seen.emplace_back(node, path);
        std::uint32_t deformed = kNone;
        std::uint32_t components = path == AnimationPath::rotation ? 4 : 3;
        if (path == AnimationPath::weights) {
          for (std::size_t d = 0; d < scene_.animation.deformed.size(); ++d) {
            if (scene_.animation.deformed[d].source == node) deformed = static_cast<std::uint32_t>(d);
          }
          if (deformed == kNone || scene_.animation.deformed[deformed].targets == 0) {
            ctx_.warn(cp, "weights channel on a node without morph targets; channel skipped");
            continue;
          }
          components = scene_.animation.deformed[deformed].targets;
        } else if (m_.nodes[g].matrix.size() == 16) {
          ctx_.warn(cp, "node " + std::to_string(g) +
                            " has a matrix, which glTF forbids on animated nodes; "
                            "channel skipped");
          continue;
        }
        const auto si = static_cast<std::size_t>(ch.sampler);
        // An interpolation outside the schema's list is allowed (the list is open), but cannot
        // be sampled: like an unknown path, the channel is skipped.
        Interpolation interpolation;
        if (!parse_interpolation(src.samplers[si].interpolation, interpolation)) {
          ctx_.warn(ap + "." + json_path("samplers", si) + ".interpolation",
                    "unknown interpolation \"" + src.samplers[si].interpolation + "\"; channel skipped");
          continue;
        }
        if (sampler_slot[si] == kNone) {
          sampler_slot[si] = static_cast<std::uint32_t>(anim.samplers.size());
          anim.samplers.push_back(
              read_sampler(src.samplers[si], ap + "." + json_path("samplers", si), path, components));
        } else if (anim.samplers[sampler_slot[si]].components != components) {
          ctx_.fail(cp + ".sampler",
                    "sampler " + std::to_string(si) + " is shared by channels of different types");
        }
        const AnimationSampler& s = anim.samplers[sampler_slot[si]];
        anim.start = any_time ? std::min(anim.start, s.times.front()) : s.times.front();
        anim.end = any_time ? std::max(anim.end, s.times.back()) : s.times.back();
        any_time = true;
        if (path == AnimationPath::weights) {
          DeformedMesh& d = scene_.animation.deformed[deformed];
          for (std::uint32_t k = 0; k < components; ++k) {
            float lo = 0.0f, hi = 0.0f;
            sampler_range(s, k, lo, hi);
            d.weight_min[k] = std::min(d.weight_min[k], lo);
            d.weight_max[k] = std::max(d.weight_max[k], hi);
          }
        }
        anim.channels.push_back({sampler_slot[si], node, path, deformed});
      }
      scene_.animation.animations.push_back(std::move(anim));
    }
  }

  AnimationSampler read_sampler(const tinygltf::AnimationSampler& src, const std::string& sp,
                                AnimationPath path, std::uint32_t components) {
    AnimationSampler s;
    s.components = components;
    if (!parse_interpolation(src.interpolation, s.interpolation)) {
      ctx_.fail(sp + ".interpolation", "unknown interpolation \"" + src.interpolation + "\"");
    }
    s.times = read_times(src.input, sp + ".input");
    const std::string op = sp + ".output";
    const tinygltf::Accessor& a = m_.accessors[static_cast<std::size_t>(src.output)];
    const std::uint32_t per_key = path == AnimationPath::weights ? 1 : components;
    if (component_count(a.type) != per_key) {
      ctx_.fail(op, std::string("expected a ") +
                        (per_key == 1   ? "SCALAR"
                         : per_key == 3 ? "VEC3"
                                        : "VEC4") +
                        " accessor for " + (path == AnimationPath::weights ? "weights" : "this path"));
    }
    if ((path == AnimationPath::translation || path == AnimationPath::scale) &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      ctx_.fail(op, "translation and scale keyframes must be FLOAT");
    }
    const std::uint64_t factor = s.interpolation == Interpolation::cubic_spline ? 3 : 1;
    const std::uint64_t expected =
        s.times.size() * factor * (path == AnimationPath::weights ? components : 1);
    if (a.count != expected) {
      ctx_.fail(op, std::to_string(a.count) + " output elements for " + std::to_string(s.times.size()) +
                        " keyframes (expected " + std::to_string(expected) + ")");
    }
    charge(a.count * per_key, sizeof(float), op, "keyframe values");
    s.values = reader_.read_floats(src.output, per_key, op);
    std::size_t bad = 0;
    if (!finite_all(s.values, bad)) {
      ctx_.fail(op, "value " + std::to_string(bad / components) + " is NaN or infinite");
    }
    if (path == AnimationPath::rotation) {
      // Value keyframes must be unit quaternions (tangents are not): normalise with a warning.
      const std::size_t stride = factor * 4, offset = factor == 3 ? 4 : 0;
      bool warned = false;
      for (std::size_t k = 0; k < s.times.size(); ++k) {
        float* q = &s.values[k * stride + offset];
        const double len =
            std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
        if (len < 1e-12) ctx_.fail(op, "rotation keyframe " + std::to_string(k) + " is the zero quaternion");
        if (std::abs(len - 1.0) > 1e-3 && !warned) {
          ctx_.warn(op, "non-unit rotation keyframes normalised");
          warned = true;
        }
        for (int c = 0; c < 4; ++c) q[c] = static_cast<float>(q[c] / len);
      }
    }
    return s;
  }

  /// Per-vertex morph boxes into the mesh-wide box and (skinned) the per-joint boxes.
  void compute_boxes(DeformedMesh& d) {
    const std::size_t joints =
        d.skin >= 0 ? scene_.animation.skins[static_cast<std::size_t>(d.skin)].joints.size() : 0;
    charge(joints, sizeof(Aabb), "skins", "the per-joint boxes of a skinned mesh");
    d.joint_boxes.assign(joints, Aabb{});
    std::vector<glm::vec3> deltas(d.targets);
    for (const DeformedPrimitive& p : d.primitives) {
      const std::size_t verts = p.base.size();
      for (std::size_t v = 0; v < verts; ++v) {
        for (std::size_t k = 0; k < d.targets; ++k) deltas[k] = p.deltas[k * verts + v];
        const Aabb box = morph_vertex_box(p.base[v], deltas, d.weight_min, d.weight_max);
        d.morph_box.expand(box);
        for (std::uint32_t i = 0; i < p.influences; ++i) {
          if (p.weights[v * p.influences + i] > 0.0f)
            d.joint_boxes[p.joints[v * p.influences + i]].expand(box);
        }
      }
    }
  }

  /// Skinned instances onto identity roots (glTF ignores the skinned node's transform for its
  /// mesh; the node stays for its children); morphed instances onto their own mesh.
  void wire_graph() {
    SceneGraph& graph = scene_.graph;
    for (DeformedMesh& d : scene_.animation.deformed) {
      if (d.skin >= 0) {
        graph.set_mesh(d.source, no_mesh);
        ctx_.charge(kNodeBytes, "skins", "the skinned meshes' root nodes");
        const std::string name = graph.name(d.source);  // add_node() may move the names
        d.node = graph.add_node(invalid_node, name, LocalTransform{}, d.mesh);
      } else {
        d.node = d.source;
        graph.set_mesh(d.node, d.mesh);
        graph.set_mesh_bounds(d.mesh, box_volumes(d.morph_box));
      }
    }
  }

  const tinygltf::Model& m_;
  const AccessorReader& reader_;
  LoadContext& ctx_;
  std::span<const NodeId> node_ids_;
  Scene& scene_;
  std::vector<Plan> plans_;
};

}  // namespace

void build_animation(const tinygltf::Model& model, const AccessorReader& reader, LoadContext& ctx,
                     std::span<const NodeId> node_ids, Scene& scene) {
  AnimationBuilder(model, reader, ctx, node_ids, scene).build();
}

void finish_animation(LoadContext& ctx, Scene& scene) {
  if (scene.animation.deformed.empty()) return;
  // The rest pose: the file's node transforms and default weights, skinned on the CPU.
  if (refresh_deformed(scene, true) != AnimateStatus::ok) {
    ctx.fail("skins",
             "a skinned or morphed mesh's rest pose is not finite (joint matrices or deltas exceed "
             "float's range)");
  }
  scene.graph.update();
}

}  // namespace cullkit::gltf_detail
