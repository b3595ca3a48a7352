// Embree 3 glue: one RTCDevice per EmbreeScene, one triangle geometry holding the flattened
// world-space triangles. Errors raised by Embree while building become exceptions; queries never
// throw (a NaN or empty ray simply misses).
#include <cullkit/oracle/embree_scene.hpp>
#include <cullkit/oracle/oracle_range.hpp>

#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace cullkit {

namespace {

constexpr std::size_t max_oracle_triangles = std::numeric_limits<std::uint32_t>::max() - 1u;

struct ErrorSink {
  std::string first_message;
  RTCError first_code{RTC_ERROR_NONE};
};

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* sink = static_cast<ErrorSink*>(user);
  if (sink->first_code == RTC_ERROR_NONE) {
    sink->first_code = code;
    sink->first_message = message != nullptr ? message : "(no message)";
  }
}

bool finite(const glm::vec3& p) noexcept {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// A ray Embree can trace (oracle_range.hpp): never handed to Embree otherwise, where it would
// fail Embree's ray.valid() assertion or trace NaN.
bool traceable(const Ray& r) noexcept {
  return oracle_ray_in_range(r);
}

std::string point_text(const glm::vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", static_cast<double>(p.x), static_cast<double>(p.y),
                static_cast<double>(p.z));
  return buf;
}

// Throws std::out_of_range for a vertex beyond kOracleMaxCoordinate; `where` names it.
void require_in_range(const glm::vec3& p, const std::string& where) {
  if (oracle_point_in_range(p) || !finite(p)) return;  // non-finite: reported as such by build()
  throw std::out_of_range("EmbreeScene: " + where + " " + point_text(p) +
                          " is outside the range the Embree oracle traces (|coordinate| <= 1e12; "
                          "docs/oracle.md)");
}

}  // namespace

struct EmbreeScene::Impl {
  ErrorSink errors;
  RTCDevice device{nullptr};
  RTCScene scene{nullptr};
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
  std::vector<TriangleRef> refs;
  /// Per flattened primitive of from_scene(): node, mesh, vertex and index counts (update() checks
  /// the scene still has this layout).
  struct Span {
    NodeId node;
    std::int32_t mesh;
    std::size_t vertices, indices;
  };
  std::vector<Span> layout;
  float* vertex_buffer{nullptr};  // Embree's vertex buffer (x, y, z, pad per vertex), owned by it
  double build_ms{0.0};

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  void check(const char* what) const {
    if (errors.first_code != RTC_ERROR_NONE) {
      throw std::runtime_error(std::string("EmbreeScene: ") + what + " failed: Embree error " +
                               std::to_string(static_cast<int>(errors.first_code)) + ": " +
                               errors.first_message);
    }
  }

  // Validates the triangle soup, then builds the device, geometry and BVH.
  void build() {
    if (indices.size() % 3 != 0) {
      throw std::invalid_argument("EmbreeScene: index count " + std::to_string(indices.size()) +
                                  " is not a multiple of 3");
    }
    if (indices.size() / 3 > max_oracle_triangles) {
      throw std::length_error("EmbreeScene: " + std::to_string(indices.size() / 3) +
                              " triangles exceed the 32-bit triangle id range");
    }
    if (positions.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw std::length_error("EmbreeScene: " + std::to_string(positions.size()) +
                              " vertices exceed 32-bit indices");
    }
    for (std::size_t i = 0; i < indices.size(); ++i) {
      if (indices[i] >= positions.size()) {
        throw std::out_of_range("EmbreeScene: index " + std::to_string(i) + " = " +
                                std::to_string(indices[i]) + " is out of range (" +
                                std::to_string(positions.size()) + " vertices)");
      }
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!finite(positions[i])) {
        throw std::invalid_argument("EmbreeScene: vertex " + std::to_string(i) +
                                    " has a NaN or infinite coordinate");
      }
      require_in_range(positions[i], "vertex " + std::to_string(i));
    }
    device = rtcNewDevice(nullptr);
    if (device == nullptr) {
      throw std::runtime_error("EmbreeScene: rtcNewDevice failed: Embree error " +
                               std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))));
    }
    rtcSetDeviceErrorFunction(device, on_embree_error, &errors);
    scene = rtcNewScene(device);
    check("rtcNewScene");
    // ROBUST: watertight traversal so rays through shared edges and vertices never slip through.
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    const auto start = std::chrono::steady_clock::now();
    const std::size_t triangles = indices.size() / 3;
    if (triangles > 0) {
      RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      check("rtcNewGeometry");
      // Embree reads 16 bytes from the last vertex: give it a padded copy (x, y, z, pad).
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
          geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 4 * sizeof(float), positions.size()));
      auto* tris = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
          geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), triangles));
      if (vertices == nullptr || tris == nullptr) {
        rtcReleaseGeometry(geometry);
        check("rtcSetNewGeometryBuffer");
        throw std::runtime_error("EmbreeScene: rtcSetNewGeometryBuffer returned no memory");
      }
      vertex_buffer = vertices;
      // Later updates only move vertices: a refit-friendly hint, honoured in two-level builds.
      rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_REFIT);
      for (std::size_t i = 0; i < positions.size(); ++i) {
        vertices[4 * i + 0] = positions[i].x;
        vertices[4 * i + 1] = positions[i].y;
        vertices[4 * i + 2] = positions[i].z;
        vertices[4 * i + 3] = 0.0f;
      }
      std::memcpy(tris, indices.data(), indices.size() * sizeof(std::uint32_t));
      rtcCommitGeometry(geometry);
      rtcAttachGeometryByID(scene, geometry, 0);
      rtcReleaseGeometry(geometry);
      check("geometry setup");
    }
    rtcCommitScene(scene);
    build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    check("rtcCommitScene");
  }
};

EmbreeScene::EmbreeScene(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EmbreeScene::EmbreeScene(EmbreeScene&&) noexcept = default;
EmbreeScene& EmbreeScene::operator=(EmbreeScene&&) noexcept = default;
EmbreeScene::~EmbreeScene() = default;

EmbreeScene EmbreeScene::from_triangles(std::span<const glm::vec3> positions,
                                        std::span<const std::uint32_t> indices) {
  auto impl = std::make_unique<Impl>();
  impl->positions.assign(positions.begin(), positions.end());
  impl->indices.assign(indices.begin(), indices.end());
  impl->build();
  impl->refs.resize(impl->indices.size() / 3);
  for (std::size_t t = 0; t < impl->refs.size(); ++t) {
    impl->refs[t] = TriangleRef{invalid_node, 0, static_cast<std::uint32_t>(t)};
  }
  return EmbreeScene(std::move(impl));
}

EmbreeScene EmbreeScene::from_scene(const Scene& scene) {
  auto impl = std::make_unique<Impl>();
  const SceneGraph& graph = scene.graph;
  std::size_t total_vertices = 0;
  std::size_t total_indices = 0;
  for (NodeId n = 0; n < graph.size(); ++n) {
    const std::int32_t mesh = graph.mesh(n);
    if (mesh == no_mesh) continue;
    if (mesh < 0 || static_cast<std::size_t>(mesh) >= scene.meshes.size()) {
      throw std::out_of_range("EmbreeScene: node " + std::to_string(n) + " refers to mesh " +
                              std::to_string(mesh) + " but the scene has " +
                              std::to_string(scene.meshes.size()) + " meshes");
    }
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(mesh)].primitives) {
      total_vertices += p.positions.size();
      total_indices += p.indices.size();
    }
  }
  if (total_indices / 3 > max_oracle_triangles ||
      total_vertices > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("EmbreeScene: the flattened scene (" + std::to_string(total_indices / 3) +
                            " triangles, " + std::to_string(total_vertices) +
                            " vertices) exceeds 32-bit ids");
  }
  impl->positions.reserve(total_vertices);
  impl->indices.reserve(total_indices);
  impl->refs.reserve(total_indices / 3);
  for (NodeId n = 0; n < graph.size(); ++n) {
    const std::int32_t mesh = graph.mesh(n);
    if (mesh == no_mesh) continue;
    const glm::mat4& world = graph.world(n);
    const auto& primitives = scene.meshes[static_cast<std::size_t>(mesh)].primitives;
    for (std::size_t pi = 0; pi < primitives.size(); ++pi) {
      const Primitive& p = primitives[pi];
      if (p.indices.size() % 3 != 0) {
        throw std::invalid_argument("EmbreeScene: mesh " + std::to_string(mesh) + " primitive " +
                                    std::to_string(pi) + " has " + std::to_string(p.indices.size()) +
                                    " indices (not a multiple of 3)");
      }
      const auto base = static_cast<std::uint32_t>(impl->positions.size());
      for (const glm::vec3& v : p.positions) {
        impl->positions.push_back(glm::vec3(world * glm::vec4(v, 1.0f)));
        require_in_range(impl->positions.back(),
                         "node " + std::to_string(n) + " (mesh " + std::to_string(mesh) + "): world vertex");
      }
      for (std::size_t i = 0; i < p.indices.size(); ++i) {
        if (p.indices[i] >= p.positions.size()) {
          throw std::out_of_range("EmbreeScene: mesh " + std::to_string(mesh) + " primitive " +
                                  std::to_string(pi) + " index " + std::to_string(i) + " is out of range");
        }
        impl->indices.push_back(base + p.indices[i]);
      }
      for (std::size_t t = 0; t < p.indices.size() / 3; ++t) {
        impl->refs.push_back(TriangleRef{n, static_cast<std::uint32_t>(pi), static_cast<std::uint32_t>(t)});
      }
      impl->layout.push_back({n, mesh, p.positions.size(), p.indices.size()});
    }
  }
  impl->build();
  return EmbreeScene(std::move(impl));
}

void EmbreeScene::update(const Scene& scene) {
  Impl& im = *impl_;
  const SceneGraph& graph = scene.graph;
  if (graph.needs_update()) {
    throw std::invalid_argument("EmbreeScene::update: the scene graph needs update() (node " +
                                std::to_string(graph.first_dirty_node()) + " changed)");
  }
  // Same instances, primitives and triangle counts as at construction, else the ids would lie.
  std::size_t k = 0;
  const auto changed = [](const std::string& what) {
    return std::invalid_argument("EmbreeScene::update: " + what +
                                 " differs from the scene the oracle was built from; build a new one");
  };
  for (NodeId n = 0; n < graph.size(); ++n) {
    const std::int32_t mesh = graph.mesh(n);
    if (mesh == no_mesh) continue;
    if (mesh < 0 || static_cast<std::size_t>(mesh) >= scene.meshes.size())
      throw changed("node " + std::to_string(n));
    for (const Primitive& p : scene.meshes[static_cast<std::size_t>(mesh)].primitives) {
      if (k >= im.layout.size() || im.layout[k].node != n || im.layout[k].mesh != mesh ||
          im.layout[k].vertices != p.positions.size() || im.layout[k].indices != p.indices.size()) {
        throw changed("node " + std::to_string(n) + " (mesh " + std::to_string(mesh) + ")");
      }
      ++k;
    }
  }
  if (k != im.layout.size()) throw changed("the number of mesh instances");
  // New world vertices, checked before Embree sees any of them (a refused update leaves the old
  // geometry in place).
  std::vector<glm::vec3> next;
  next.reserve(im.positions.size());
  std::size_t prim_index = 0;
  NodeId last = invalid_node;
  for (const Impl::Span& s : im.layout) {
    if (s.node != last) {
      prim_index = 0;
      last = s.node;
    }
    const Primitive& p = scene.meshes[static_cast<std::size_t>(s.mesh)].primitives[prim_index++];
    const glm::mat4& world = graph.world(s.node);
    for (const glm::vec3& v : p.positions) {
      next.push_back(glm::vec3(world * glm::vec4(v, 1.0f)));
      if (!finite(next.back())) {
        throw std::invalid_argument("EmbreeScene::update: node " + std::to_string(s.node) +
                                    " has a NaN or infinite world vertex");
      }
      require_in_range(next.back(), "node " + std::to_string(s.node) + ": world vertex");
    }
  }
  im.positions = std::move(next);
  if (im.vertex_buffer == nullptr) return;  // no triangles
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < im.positions.size(); ++i) {
    im.vertex_buffer[4 * i + 0] = im.positions[i].x;
    im.vertex_buffer[4 * i + 1] = im.positions[i].y;
    im.vertex_buffer[4 * i + 2] = im.positions[i].z;
  }
  RTCGeometry geometry = rtcGetGeometry(im.scene, 0);
  rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geometry);
  rtcCommitScene(im.scene);
  im.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  im.check("EmbreeScene::update");
}

namespace {

void fill_ray(RTCRay& out, const Ray& ray) noexcept {
  out.org_x = ray.origin.x;
  out.org_y = ray.origin.y;
  out.org_z = ray.origin.z;
  out.dir_x = ray.direction.x;
  out.dir_y = ray.direction.y;
  out.dir_z = ray.direction.z;
  out.tnear = ray.tmin;
  out.tfar = ray.tmax;
  out.time = 0.0f;
  out.mask = 0xffffffffu;
  out.id = 0;
  out.flags = 0;
}

// The OracleHit of a traced RTCRayHit (no hit when geomID is invalid).
OracleHit to_oracle_hit(const RTCRayHit& rh) noexcept {
  OracleHit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    h.t = rh.ray.tfar;
    h.triangle = rh.hit.primID;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
    h.normal = glm::vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  }
  return h;
}

// Throws std::invalid_argument unless a batch has one hit per ray.
void check_batch_sizes(std::span<const Ray> rays, std::span<OracleHit> hits) {
  if (hits.size() != rays.size()) {
    throw std::invalid_argument("EmbreeScene: hits.size() " + std::to_string(hits.size()) +
                                " != rays.size() " + std::to_string(rays.size()));
  }
}

}  // namespace

OracleHit EmbreeScene::intersect(const Ray& ray) const {
  if (!traceable(ray)) return OracleHit{};
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  fill_ray(rh.ray, ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  return to_oracle_hit(rh);
}

bool EmbreeScene::occluded(const Ray& ray) const {
  if (!traceable(ray)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay r;
  fill_ray(r, ray);
  rtcOccluded1(impl_->scene, &context, &r);
  // Embree sets tfar to -inf when the ray is occluded.
  return r.tfar == -std::numeric_limits<float>::infinity();
}

namespace {

template <int N, typename PacketT, typename Fn>
void intersect_packets(RTCScene scene, std::span<const Ray> rays, std::span<OracleHit> hits, Fn&& trace) {
  check_batch_sizes(rays, hits);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (std::size_t base = 0; base < rays.size(); base += N) {
    alignas(64) int valid[N];
    PacketT packet;
    for (int k = 0; k < N; ++k) {
      const std::size_t i = base + static_cast<std::size_t>(k);
      const bool active = i < rays.size() && traceable(rays[i]);
      valid[k] = active ? -1 : 0;
      const Ray r = i < rays.size() ? rays[i] : Ray{};
      packet.ray.org_x[k] = r.origin.x;
      packet.ray.org_y[k] = r.origin.y;
      packet.ray.org_z[k] = r.origin.z;
      packet.ray.dir_x[k] = r.direction.x;
      packet.ray.dir_y[k] = r.direction.y;
      packet.ray.dir_z[k] = r.direction.z;
      packet.ray.tnear[k] = active ? r.tmin : 0.0f;
      packet.ray.tfar[k] = active ? r.tmax : -1.0f;
      packet.ray.time[k] = 0.0f;
      packet.ray.mask[k] = 0xffffffffu;
      packet.ray.id[k] = static_cast<unsigned>(k);
      packet.ray.flags[k] = 0;
      packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    trace(valid, scene, &context, &packet);
    for (int k = 0; k < N; ++k) {
      const std::size_t i = base + static_cast<std::size_t>(k);
      if (i >= rays.size()) break;
      OracleHit h;
      if (valid[k] != 0 && packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
        h.t = packet.ray.tfar[k];
        h.triangle = packet.hit.primID[k];
        h.u = packet.hit.u[k];
        h.v = packet.hit.v[k];
        h.normal = glm::vec3(packet.hit.Ng_x[k], packet.hit.Ng_y[k], packet.hit.Ng_z[k]);
      }
      hits[i] = h;
    }
  }
}

}  // namespace

void EmbreeScene::intersect8(std::span<const Ray> rays, std::span<OracleHit> hits) const {
  intersect_packets<8, RTCRayHit8>(impl_->scene, rays, hits,
                                   [](const int* valid, RTCScene s, RTCIntersectContext* c, RTCRayHit8* p) {
                                     rtcIntersect8(valid, s, c, p);
                                   });
}

void EmbreeScene::intersect16(std::span<const Ray> rays, std::span<OracleHit> hits) const {
  intersect_packets<16, RTCRayHit16>(
      impl_->scene, rays, hits, [](const int* valid, RTCScene s, RTCIntersectContext* c, RTCRayHit16* p) {
        rtcIntersect16(valid, s, c, p);
      });
}

void EmbreeScene::intersect_stream(std::span<const Ray> rays, std::span<OracleHit> hits) const {
  check_batch_sizes(rays, hits);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);  // RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT
  // Chunks on the stack: the oracle allocates nothing per batch either.
  constexpr std::size_t chunk = 256;
  RTCRayHit stream[chunk];
  for (std::size_t base = 0; base < rays.size(); base += chunk) {
    const std::size_t n = std::min(chunk, rays.size() - base);
    for (std::size_t k = 0; k < n; ++k) {
      const Ray& r = rays[base + k];
      RTCRayHit& rh = stream[k];
      fill_ray(rh.ray, r);
      if (!traceable(r)) {  // Embree skips a ray with tnear > tfar
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = -1.0f;
      }
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect1M(impl_->scene, &context, stream, static_cast<unsigned>(n), sizeof(RTCRayHit));
    for (std::size_t k = 0; k < n; ++k) hits[base + k] = to_oracle_hit(stream[k]);
  }
}

std::size_t EmbreeScene::triangle_count() const noexcept {
  return impl_->indices.size() / 3;
}

TriangleRef EmbreeScene::triangle_ref(std::uint32_t triangle) const noexcept {
  if (triangle >= impl_->refs.size()) return TriangleRef{};
  return impl_->refs[triangle];
}

double EmbreeScene::build_ms() const noexcept {
  return impl_->build_ms;
}

std::span<const glm::vec3> EmbreeScene::positions() const noexcept {
  return impl_->positions;
}

std::span<const std::uint32_t> EmbreeScene::indices() const noexcept {
  return impl_->indices;
}

}  // namespace cullkit
