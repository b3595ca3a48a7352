#pragma once
// The error thrown when a scene cannot be loaded or generated.
#include <stdexcept>
#include <string>

namespace cullkit {

/// A scene file or specification was refused. what() is "FILE: PATH: reason".
class LoadError : public std::runtime_error {
 public:
  /// `file` is the input, `json_path` where in it (e.g. "meshes[3].primitives[0].indices",
  /// empty for the whole file), `reason` what is wrong.
  LoadError(std::string file, std::string json_path, std::string reason);
  /// The input file (or generator spec).
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  /// Location inside the file.
  [[nodiscard]] const std::string& json_path() const noexcept { return json_path_; }
  /// What is wrong.
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_, json_path_, reason_;
};

}  // namespace cullkit
