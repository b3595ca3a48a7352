// Camera-path JSON files and default paths.
#include "path_io.hpp"

#include "output_file.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <numbers>

namespace cullkit::cli {
namespace {

nlohmann::json vec_json(const glm::vec3& v) {
  return nlohmann::json::array({v.x, v.y, v.z});
}

glm::vec3 vec_from(const nlohmann::json& j, const std::string& source, const std::string& what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number()) {
    throw PathFileError(source + ": " + what + " must be an array of 3 numbers");
  }
  const glm::vec3 v(j[0].get<float>(), j[1].get<float>(), j[2].get<float>());
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
    throw PathFileError(source + ": " + what + " is not finite");
  }
  return v;
}

}  // namespace

nlohmann::json path_to_json(const CameraPathDesc& desc, float length) {
  nlohmann::json j;
  j["format"] = "cullkit-camera-path";
  j["version"] = 1;
  j["spline"] = desc.spline.kind == SplineKind::c2_aframe ? "c2_aframe" : "c1_catmull_rom";
  j["closed"] = desc.spline.closed;
  j["look"] = desc.look == LookMode::target ? "target" : "tangent";
  if (desc.look == LookMode::target) j["target"] = vec_json(desc.look_target);
  j["up"] = vec_json(desc.up);
  j["fovy_deg"] = desc.fovy_degrees;
  j["length"] = length;
  auto& w = j["waypoints"] = nlohmann::json::array();
  for (const glm::vec3& p : desc.waypoints) w.push_back(vec_json(p));
  return j;
}

CameraPathDesc path_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw PathFileError(source + ": a path file is a JSON object");
  if (j.value("format", std::string()) != "cullkit-camera-path") {
    throw PathFileError(source + ": \"format\" must be \"cullkit-camera-path\"");
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1) {
    throw PathFileError(source + ": unsupported \"version\" (expected 1)");
  }
  CameraPathDesc d;
  const std::string spline = j.value("spline", std::string("c2_aframe"));
  if (spline == "c2_aframe") {
    d.spline.kind = SplineKind::c2_aframe;
  } else if (spline == "c1_catmull_rom") {
    d.spline.kind = SplineKind::c1_catmull_rom;
  } else {
    throw PathFileError(source + ": \"spline\" must be \"c2_aframe\" or \"c1_catmull_rom\"");
  }
  if (j.contains("closed") && !j["closed"].is_boolean())
    throw PathFileError(source + ": \"closed\" must be a boolean");
  d.spline.closed = j.value("closed", false);
  const std::string look = j.value("look", std::string("tangent"));
  if (look == "target") {
    d.look = LookMode::target;
    if (!j.contains("target")) throw PathFileError(source + ": \"look\": \"target\" needs \"target\"");
    d.look_target = vec_from(j["target"], source, "\"target\"");
  } else if (look == "tangent") {
    d.look = LookMode::tangent;
  } else {
    throw PathFileError(source + ": \"look\" must be \"target\" or \"tangent\"");
  }
  if (j.contains("up")) d.up = vec_from(j["up"], source, "\"up\"");
  if (j.contains("fovy_deg")) {
    if (!j["fovy_deg"].is_number()) throw PathFileError(source + ": \"fovy_deg\" must be a number");
    d.fovy_degrees = j["fovy_deg"].get<float>();
  }
  if (!j.contains("waypoints") || !j["waypoints"].is_array()) {
    throw PathFileError(source + ": \"waypoints\" must be an array of [x, y, z]");
  }
  if (j["waypoints"].size() > 100000) throw PathFileError(source + ": more than 100000 waypoints");
  for (std::size_t i = 0; i < j["waypoints"].size(); ++i) {
    d.waypoints.push_back(vec_from(j["waypoints"][i], source, "waypoints[" + std::to_string(i) + "]"));
  }
  try {
    const CameraPath check(d);  // validates waypoints, up, fovy
  } catch (const std::invalid_argument& e) {
    throw PathFileError(source + ": " + e.what());
  }
  return d;
}

CameraPathDesc read_path_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw PathFileError(file.string() + ": cannot open path file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw PathFileError(file.string() + ": not valid JSON (" + what + ")");
  }
  return path_from_json(j, file.string());
}

void write_path_file(const CameraPathDesc& desc, const std::filesystem::path& file) {
  const CameraPath path(desc);
  try {
    write_output_file(file.string(), path_to_json(desc, path.length()).dump(2) + "\n");
  } catch (const OutputError& e) {
    throw PathFileError(e.what());
  }
}

Aabb scene_bounds(const Scene& scene) {
  Aabb box;
  const auto parents = scene.graph.parents();
  for (NodeId n = 0; n < parents.size(); ++n) {
    if (parents[n] == invalid_node) box.expand(scene.graph.subtree_bounds(n).aabb);
  }
  return box;
}

CameraPathDesc orbit_path(const Aabb& bounds, float fovy_degrees) {
  CameraPathDesc d;
  const glm::vec3 c = bounds.empty() ? glm::vec3(0.0f) : bounds.center();
  const glm::vec3 h = bounds.empty() ? glm::vec3(1.0f) : glm::max(bounds.half_extents(), glm::vec3(1e-3f));
  // Far enough that the whole bounding sphere fits in the vertical field of view, raised so the
  // camera looks down on the scene at about 25 degrees.
  const float radius = glm::length(h);
  const float fit = radius / std::sin(0.5f * fovy_degrees * std::numbers::pi_v<float> / 180.0f);
  const float ring = std::max(fit * 0.9f, 1.2f * std::max(h.x, h.z) + 1.0f);
  const float height = c.y + std::max(h.y * 1.2f, ring * 0.45f);
  for (int i = 0; i < 8; ++i) {
    const float a = static_cast<float>(i) * std::numbers::pi_v<float> / 4.0f;
    d.waypoints.emplace_back(c.x + ring * std::cos(a), height, c.z + ring * std::sin(a));
  }
  d.spline = {SplineKind::c2_aframe, true};
  d.look = LookMode::target;
  d.look_target = c;
  d.fovy_degrees = fovy_degrees;
  return d;
}

CameraPathDesc walk_path(const Scene& scene, float fovy_degrees) {
  const std::size_t cells = scene.cells.size();
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> adj(cells);  // (cell, portal)
  for (std::uint32_t p = 0; p < scene.portals.size(); ++p) {
    const Portal& portal = scene.portals[p];
    if (portal.cells[0] >= cells || portal.cells[1] >= cells || portal.cells[0] == portal.cells[1]) continue;
    if (portal.polygon.size() < 3) continue;
    adj[portal.cells[0]].emplace_back(portal.cells[1], p);
    adj[portal.cells[1]].emplace_back(portal.cells[0], p);
  }
  auto bfs = [&](std::uint32_t from, std::vector<std::int64_t>& via) {
    std::vector<int> dist(cells, -1);
    via.assign(cells, -1);
    std::deque<std::uint32_t> queue{from};
    dist[from] = 0;
    std::uint32_t far = from;
    while (!queue.empty()) {
      const std::uint32_t c = queue.front();
      queue.pop_front();
      if (dist[c] > dist[far]) far = c;
      for (const auto& [next, portal] : adj[c]) {
        if (dist[next] >= 0) continue;
        dist[next] = dist[c] + 1;
        via[next] = (static_cast<std::int64_t>(portal) << 32) | c;
        queue.push_back(next);
      }
    }
    return far;
  };
  if (cells < 2 || scene.portals.empty()) return orbit_path(scene_bounds(scene), 60.0f);
  std::vector<std::int64_t> via;
  const std::uint32_t a = bfs(0, via);
  const std::uint32_t b = bfs(a, via);
  if (a == b) return orbit_path(scene_bounds(scene), 60.0f);
  // Walk back from b to a through the BFS tree, collecting room centres and doorway centres.
  std::vector<glm::vec3> points;
  auto eye_in = [&](const Aabb& box) {
    const float floor = box.min.y;
    const float eye = std::min(1.6f, 0.55f * (box.max.y - box.min.y));
    return glm::vec3(box.center().x, floor + eye, box.center().z);
  };
  std::uint32_t c = b;
  points.push_back(eye_in(scene.cells[c].bounds));
  while (c != a && points.size() < 400) {
    const auto portal = static_cast<std::uint32_t>(via[c] >> 32);
    const auto prev = static_cast<std::uint32_t>(via[c] & 0xffffffff);
    glm::vec3 centre(0.0f);
    for (const glm::vec3& v : scene.portals[portal].polygon) centre += v;
    centre /= static_cast<float>(scene.portals[portal].polygon.size());
    const glm::vec3 room = eye_in(scene.cells[prev].bounds);
    // Doorways: pass through their centre at eye height, clamped into the opening.
    float lo = INFINITY;
    float hi = -INFINITY;
    for (const glm::vec3& v : scene.portals[portal].polygon) {
      lo = std::min(lo, v.y);
      hi = std::max(hi, v.y);
    }
    centre.y = std::clamp(room.y, lo + 0.1f * (hi - lo), hi - 0.1f * (hi - lo));
    points.push_back(centre);
    points.push_back(room);
    c = prev;
  }
  std::reverse(points.begin(), points.end());
  // Drop coincident neighbours (a doorway at a room centre would give a zero-length segment).
  std::vector<glm::vec3> clean;
  for (const glm::vec3& p : points) {
    if (clean.empty() || glm::length(p - clean.back()) > 1e-3f) clean.push_back(p);
  }
  if (clean.size() < 2) return orbit_path(scene_bounds(scene), 60.0f);
  CameraPathDesc d;
  d.waypoints = std::move(clean);
  d.spline = {SplineKind::c1_catmull_rom, false};
  d.look = LookMode::tangent;
  d.fovy_degrees = fovy_degrees;
  return d;
}

CameraPathDesc default_path(const Scene& scene) {
  if (!scene.cells.empty() && !scene.portals.empty()) return walk_path(scene);
  return orbit_path(scene_bounds(scene));
}

}  // namespace cullkit::cli
