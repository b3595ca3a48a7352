#pragma once
// A camera as described by a scene file (glTF camera on a node). The raster module turns it into
// matrices; here it is plain data.
#include <cullkit/scene/scene_graph.hpp>

#include <limits>
#include <string>

namespace cullkit {

/// Projection parameters of a scene camera; the camera looks down its node's local -z.
struct CameraDesc {
  enum class Kind { perspective, orthographic };
  std::string name;                  ///< Name.
  Kind kind{Kind::perspective};      ///< Projection kind.
  float yfov{0.8f};                  ///< Vertical field of view, radians (perspective).
  float aspect{0.0f};                ///< Width / height; 0 = take it from the viewport.
  float znear{0.1f};                 ///< Near plane distance (> 0).
  float zfar{std::numeric_limits<float>::infinity()};  ///< Far plane; infinity = infinite far.
  float xmag{1.0f};                  ///< Orthographic half width.
  float ymag{1.0f};                  ///< Orthographic half height.
  NodeId node{invalid_node};         ///< Node carrying the camera (its world matrix is the pose).
};

}  // namespace cullkit
