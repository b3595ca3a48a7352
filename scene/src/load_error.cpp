// LoadError: the message is built once so what() is cheap and stable.
#include <cullkit/scene/load_error.hpp>

#include <utility>

namespace cullkit {

namespace {

std::string format_load_error(const std::string& file, const std::string& json_path,
                              const std::string& reason) {
  // Sized up front and appended piecewise (GCC 12 misreports -Wrestrict on chained operator+).
  std::string message;
  message.reserve(file.size() + json_path.size() + reason.size() + 4);
  message.append(file).append(": ");
  if (!json_path.empty()) message.append(json_path).append(": ");
  message.append(reason);
  return message;
}

}  // namespace

LoadError::LoadError(std::string file, std::string json_path, std::string reason)
    : std::runtime_error(format_load_error(file, json_path, reason)),
      file_(std::move(file)),
      json_path_(std::move(json_path)),
      reason_(std::move(reason)) {}

}  // namespace cullkit
