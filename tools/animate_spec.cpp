// `--animate` and `--time` (animate_spec.hpp).
#include "animate_spec.hpp"

#include "cli_common.hpp"
#include "cli_parse.hpp"

#include <CLI/CLI.hpp>
#include <cullkit/scene/animation.hpp>

#include <stdexcept>

namespace cullkit::cli {

AnimateSpec parse_animate_spec(const std::string& text, const std::string& option) {
  const auto a = text.find(':');
  const auto b = a == std::string::npos ? std::string::npos : text.find(':', a + 1);
  if (b == std::string::npos || text.find(':', b + 1) != std::string::npos) {
    throw CLI::ValidationError(option,
                               "expected START:END:STEPS (seconds, seconds, frames), got '" + text + "'");
  }
  AnimateSpec s;
  s.start = parse_float(text.substr(0, a), option, "START");
  s.end = parse_float(text.substr(a + 1, b - a - 1), option, "END");
  s.steps = static_cast<std::uint32_t>(parse_whole(text.substr(b + 1), option, 1, 100000));
  if (s.end < s.start) throw CLI::ValidationError(option, "END is before START");
  return s;
}

void play_scene_at(Scene& scene, double t) {
  if (animate(scene, t) != AnimateStatus::ok) {
    throw std::runtime_error("the scene's pose at t = " + std::to_string(t) +
                             " s is not finite (a joint matrix or deformed vertex overflows float)");
  }
}

}  // namespace cullkit::cli
