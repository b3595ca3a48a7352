// Strict parsing of the shared option values (cli_parse.hpp).
#include "cli_parse.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

namespace cullkit::cli {
namespace {

// Splits on `sep`, keeping empty items ("a,,b" has three) so they can be refused.
std::vector<std::string> split_keep_empty(const std::string& text, char sep) {
  std::vector<std::string> out(1);
  for (char c : text) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

glm::vec3 parse_vec(const std::string& key, const std::string& value) {
  const std::vector<std::string> parts = split_keep_empty(value, ',');
  if (parts.size() != 3) {
    throw CLI::ValidationError("--camera", key + " expects three numbers X,Y,Z, got '" + value + "'");
  }
  glm::vec3 v;
  for (int k = 0; k < 3; ++k) {
    v[k] = parse_float(parts[static_cast<std::size_t>(k)], "--camera", key);
    if (std::fabs(v[k]) > kMaxCameraCoordinate) {
      throw CLI::ValidationError("--camera", key + " coordinate " + parts[static_cast<std::size_t>(k)] +
                                                 " is too far for float (|x| <= 1e15)");
    }
  }
  return v;
}

}  // namespace

ImageSize parse_size(const std::string& text, const std::string& option) {
  const auto x = text.find_first_of("xX");
  const std::string expect = "expected WxH with 1 <= W, H <= " + std::to_string(kMaxImageSide);
  if (x == std::string::npos) throw CLI::ValidationError(option, expect + ", got '" + text + "'");
  const std::string w = text.substr(0, x);
  const std::string h = text.substr(x + 1);
  if (!all_digits(w) || !all_digits(h)) throw CLI::ValidationError(option, expect + ", got '" + text + "'");
  ImageSize s;
  s.width = static_cast<int>(parse_whole(w, option, 1, kMaxImageSide));
  s.height = static_cast<int>(parse_whole(h, option, 1, kMaxImageSide));
  return s;
}

std::uint64_t parse_whole(const std::string& text, const std::string& option, std::uint64_t min,
                          std::uint64_t max) {
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!all_digits(text)) {
    throw CLI::ValidationError(option, "expected a whole number in " + range + ", got '" + text + "'");
  }
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && (v < min || v > max))) {
    throw CLI::ValidationError(option, text + " is out of range " + range);
  }
  if (ec != std::errc() || end != text.data() + text.size()) {
    throw CLI::ValidationError(option, "expected a whole number in " + range + ", got '" + text + "'");
  }
  return v;
}

float parse_float(const std::string& text, const std::string& option, const std::string& what) {
  float v = 0.0f;
  const char* first = text.data();
  if (!text.empty() && text.front() == '+') ++first;  // from_chars takes no '+'
  const auto [end, ec] = std::from_chars(first, text.data() + text.size(), v, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) {
    throw CLI::ValidationError(option, what + " " + text + " is out of float's range");
  }
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw CLI::ValidationError(option, what + " expects a finite number, got '" + text + "'");
  }
  return v;
}

CullStage parse_stages(const std::string& text) {
  const std::string names = "frustum, backface, portal, occlusion, all, none";
  if (text.empty()) throw CLI::ValidationError("--cull", "empty stage list (use " + names + ")");
  if (text == "all") return CullStage::all;
  if (text == "none") return CullStage::none;
  CullStage s = CullStage::none;
  for (const std::string& name : split_keep_empty(text, ',')) {
    if (name == "frustum") {
      s = s | CullStage::frustum;
    } else if (name == "backface") {
      s = s | CullStage::backface;
    } else if (name == "portal") {
      s = s | CullStage::portal;
    } else if (name == "occlusion") {
      s = s | CullStage::occlusion;
    } else if (name.empty()) {
      throw CLI::ValidationError("--cull", "empty stage name in '" + text + "'");
    } else {
      throw CLI::ValidationError("--cull",
                                 "unknown stage '" + name + "' (" + names + "; all and none stand alone)");
    }
  }
  return s;
}

std::string stages_to_string(CullStage stages) {
  std::string out;
  const std::pair<CullStage, const char*> names[] = {{CullStage::frustum, "frustum"},
                                                     {CullStage::portal, "portal"},
                                                     {CullStage::backface, "backface"},
                                                     {CullStage::occlusion, "occlusion"}};
  for (const auto& [s, n] : names) {
    if (!has_stage(stages, s)) continue;
    if (!out.empty()) out += ",";
    out += n;
  }
  return out.empty() ? "none" : out;
}

std::vector<CullStructure> parse_structures(const std::string& text) {
  const std::string names = "flat, graph, octree, quadtree, kdtree, bsp, bvh, all";
  if (text.empty()) throw CLI::ValidationError("--structure", "empty structure list (use " + names + ")");
  if (text == "all") {
    return {CullStructure::flat,   CullStructure::graph, CullStructure::octree, CullStructure::quadtree,
            CullStructure::kdtree, CullStructure::bsp,   CullStructure::bvh};
  }
  std::vector<CullStructure> out;
  for (const std::string& name : split_keep_empty(text, ',')) {
    CullStructure s{};
    if (name.empty()) throw CLI::ValidationError("--structure", "empty structure name in '" + text + "'");
    if (!parse_structure(name.c_str(), s)) {
      throw CLI::ValidationError("--structure", "unknown structure '" + name + "' (" + names + ")");
    }
    out.push_back(s);
  }
  return out;
}

CullStructure parse_structure_name(const std::string& text, const std::string& command) {
  if (text == "all" || text.find(',') != std::string::npos) {
    throw CLI::ValidationError("--structure", command + " takes one structure, got '" + text + "'");
  }
  return parse_structures(text).front();
}

CameraSpec parse_camera_spec(const std::string& text) {
  CameraSpec spec;
  bool have_eye = false;
  bool have_target = false;
  for (const std::string& part : split_keep_empty(text, ':')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) {
      throw CLI::ValidationError("--camera",
                                 "expected key=value parts (eye, target, up, fovy), got '" + part + "'");
    }
    const std::string key = part.substr(0, eq);
    const std::string value = part.substr(eq + 1);
    if (key == "eye") {
      spec.eye = parse_vec(key, value);
      have_eye = true;
    } else if (key == "target") {
      spec.target = parse_vec(key, value);
      have_target = true;
    } else if (key == "up") {
      spec.up = parse_vec(key, value);
    } else if (key == "fovy") {
      spec.fovy_degrees = parse_float(value, "--camera", "fovy");
      if (!(spec.fovy_degrees > 0.0f && spec.fovy_degrees < 180.0f)) {
        throw CLI::ValidationError("--camera", "fovy must be in (0, 180) degrees, got '" + value + "'");
      }
      if (spec.fovy_degrees < kMinFovyDegrees) {
        throw CLI::ValidationError("--camera", "fovy " + value +
                                                   " degrees is too small for float (the frustum's side "
                                                   "planes coincide); the smallest is 0.01");
      }
    } else {
      throw CLI::ValidationError("--camera", "unknown key '" + key + "' (eye, target, up, fovy)");
    }
  }
  if (!have_eye || !have_target) throw CLI::ValidationError("--camera", "needs eye=X,Y,Z and target=X,Y,Z");
  const glm::vec3 d = spec.target - spec.eye;
  if (glm::length(d) == 0.0f) throw CLI::ValidationError("--camera", "eye and target coincide");
  // The view direction must be resolvable at the eye's magnitude: a few hundred float ulps.
  const float magnitude = std::max({1.0f, glm::length(spec.eye), glm::length(spec.target)});
  if (glm::length(d) < 1e-5f * magnitude) {
    throw CLI::ValidationError("--camera",
                               "eye and target are too close for float at that distance from the origin "
                               "(|target - eye| must be at least 1e-5 of |eye|)");
  }
  if (glm::length(spec.up) < 1e-6f ||
      glm::length(glm::cross(glm::normalize(d), glm::normalize(spec.up))) < 1e-4f) {
    throw CLI::ValidationError("--camera", "up must be non-zero and not parallel to the view direction");
  }
  return spec;
}

CameraChoice parse_camera_choice(const std::string& text) {
  CameraChoice c;
  if (text.empty()) return c;
  if (text.rfind("gltf:", 0) == 0) {
    c.kind = CameraChoice::Kind::gltf_index;
    c.index = static_cast<std::size_t>(
        parse_whole(text.substr(5), "--camera", 0, std::numeric_limits<std::uint32_t>::max()));
    return c;
  }
  if (text.find('=') != std::string::npos) {
    c.kind = CameraChoice::Kind::spec;
    c.spec = parse_camera_spec(text);
    return c;
  }
  c.kind = CameraChoice::Kind::name;
  c.name = text;
  return c;
}

}  // namespace cullkit::cli
