#pragma once
// The error every index builder throws on bad input (building is not a per-frame path).
#include <stdexcept>
#include <string>

namespace cullkit {

/// An index refused its input; what() names the structure, the primitive and the problem, e.g.
/// "Bvh: primitive 17 (id 42) has NaN or infinite bounds".
class SpatialBuildError : public std::invalid_argument {
 public:
  /// Builds the error from a complete message.
  explicit SpatialBuildError(const std::string& message) : std::invalid_argument(message) {}
};

}  // namespace cullkit
