// Mesh helpers: strip/fan conversion with the glTF winding rules, normals, topology flags.
#include <cullkit/scene/halfedge_mesh.hpp>
#include <cullkit/scene/mesh.hpp>

#include <glm/geometric.hpp>

#include <cmath>

namespace cullkit {

std::size_t Mesh::triangle_count() const noexcept {
  std::size_t n = 0;
  for (const Primitive& p : primitives) n += p.triangle_count();
  return n;
}

std::size_t Mesh::vertex_count() const noexcept {
  std::size_t n = 0;
  for (const Primitive& p : primitives) n += p.positions.size();
  return n;
}

bool Mesh::closed() const noexcept {
  if (primitives.empty()) return false;
  for (const Primitive& p : primitives) {
    if (!p.closed) return false;
  }
  return true;
}

namespace {

bool degenerate(std::uint32_t a, std::uint32_t b, std::uint32_t c) noexcept {
  return a == b || b == c || a == c;
}

void push_triangle(std::vector<std::uint32_t>& out, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (degenerate(a, b, c)) return;  // strips use repeated indices as restarts / joins
  out.push_back(a);
  out.push_back(b);
  out.push_back(c);
}

}  // namespace

std::vector<std::uint32_t> strip_to_list(std::span<const std::uint32_t> strip) {
  std::vector<std::uint32_t> out;
  if (strip.size() < 3) return out;
  out.reserve((strip.size() - 2) * 3);
  // glTF 2.0, TRIANGLE_STRIP: triangle i is {v_i, v_{i+1+i%2}, v_{i+2-i%2}}, i.e. every odd
  // triangle swaps its last two vertices so that all triangles keep the first one's winding.
  for (std::size_t i = 0; i + 2 < strip.size(); ++i) {
    if (i % 2 == 0) {
      push_triangle(out, strip[i], strip[i + 1], strip[i + 2]);
    } else {
      push_triangle(out, strip[i], strip[i + 2], strip[i + 1]);
    }
  }
  return out;
}

std::vector<std::uint32_t> fan_to_list(std::span<const std::uint32_t> fan) {
  std::vector<std::uint32_t> out;
  if (fan.size() < 3) return out;
  out.reserve((fan.size() - 2) * 3);
  // glTF 2.0, TRIANGLE_FAN: triangle i is {v_{i+1}, v_{i+2}, v_0}; the rotation (v_0, v_{i+1},
  // v_{i+2}) has the same winding.
  for (std::size_t i = 0; i + 2 < fan.size(); ++i) push_triangle(out, fan[0], fan[i + 1], fan[i + 2]);
  return out;
}

void compute_vertex_normals(Primitive& p) {
  p.normals.assign(p.positions.size(), glm::vec3(0.0f));
  const std::size_t n = p.positions.size();
  for (std::size_t t = 0; t + 2 < p.indices.size(); t += 3) {
    const std::uint32_t a = p.indices[t], b = p.indices[t + 1], c = p.indices[t + 2];
    if (a >= n || b >= n || c >= n) continue;
    // The unnormalised cross product has length 2 * area: summing it weights faces by area.
    const glm::vec3 w = glm::cross(p.positions[b] - p.positions[a], p.positions[c] - p.positions[a]);
    p.normals[a] += w;
    p.normals[b] += w;
    p.normals[c] += w;
  }
  for (glm::vec3& v : p.normals) {
    const float len = glm::length(v);
    // Vertices without (non-degenerate) faces get +y rather than NaN.
    v = (len > 0.0f && std::isfinite(len)) ? v / len : glm::vec3(0.0f, 1.0f, 0.0f);
  }
}

void update_topology(Primitive& p) {
  const HalfedgeMesh he = HalfedgeMesh::build(p.positions, p.indices);
  const Topology& t = he.topology();
  p.closed = t.closed;
  p.solid = t.outward;
  p.backface_safe = t.closed && t.consistently_oriented && !p.double_sided;
}

}  // namespace cullkit
