#pragma once
// Seeded procedural scenes from 10 to 1,000,000 objects. The same parameters give the same scene
// on every machine (own PRNG, no std::distribution).
#include <cullkit/scene/scene.hpp>

#include <cstdint>
#include <string_view>

namespace cullkit {

/// A street grid of box buildings of varied heights (strong occluders) on a ground plane.
struct CityParams {
  std::size_t objects{10000};  ///< Buildings (the ground adds one object).
  std::uint64_t seed{1};       ///< PRNG seed.
  float block{20.0f};          ///< Block pitch in metres (building footprint + street).
  float street{8.0f};          ///< Street width in metres.
  float max_height{60.0f};     ///< Tallest building in metres.
};
/// An indoor maze of rooms joined by doorways; every room is a Cell and every doorway a Portal.
struct RoomsParams {
  std::size_t objects{1000};  ///< Objects (furniture and walls) in total, spread over the rooms.
  std::uint64_t seed{1};      ///< PRNG seed.
  std::size_t rooms{0};       ///< Rooms; 0 = about objects / 20.
  float room_size{10.0f};     ///< Room edge length in metres.
  float wall_height{3.0f};    ///< Wall height in metres.
};
/// Instances of a few meshes, uniform or clustered in a cube.
struct ScatterParams {
  std::size_t objects{10000};  ///< Instances.
  std::uint64_t seed{1};       ///< PRNG seed.
  bool clustered{false};       ///< Gaussian clusters instead of uniform.
  float extent{0.0f};          ///< Cube half size in metres; 0 = scaled with the count.
};

/// Generates a city scene.
[[nodiscard]] Scene generate_city(const CityParams& params);
/// Generates a rooms scene (with cells and portals).
[[nodiscard]] Scene generate_rooms(const RoomsParams& params);
/// Generates a scatter scene.
[[nodiscard]] Scene generate_scatter(const ScatterParams& params);
/// Generates from a spec "NAME:key=value,..." (NAME = city|rooms|scatter; keys as the params,
/// `n` = objects, `seed`, `clustered=1`, ...). Throws LoadError on a bad spec or a count outside
/// [1, 1,000,000].
[[nodiscard]] Scene generate_scene(std::string_view spec);

}  // namespace cullkit
