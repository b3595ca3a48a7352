// Generator specifications "NAME:key=value,...": strict parsing (unknown names and keys, missing
// or trailing characters, out-of-range values are all errors naming the offending key).
#include <cullkit/scene/load_error.hpp>
#include <cullkit/scene/scene_generators.hpp>
#include <cullkit/scene/scene_motion.hpp>

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace cullkit {

namespace {

constexpr std::string_view kPrefix = "gen:";
constexpr std::uint64_t kMaxObjects = 1000000;

struct KeyValue {
  std::string_view key, value;
};

class SpecParser {
 public:
  explicit SpecParser(std::string_view spec) : spec_(spec) {}

  [[noreturn]] void fail(std::string_view key, const std::string& reason) const {
    throw LoadError(std::string(spec_), std::string(key), reason);
  }

  std::uint64_t integer(const KeyValue& kv, std::uint64_t lo, std::uint64_t hi) const {
    std::uint64_t v = 0;
    const char* end = kv.value.data() + kv.value.size();
    const auto [ptr, ec] = std::from_chars(kv.value.data(), end, v);
    if (kv.value.empty() || ec == std::errc::invalid_argument || ptr != end) {
      fail(kv.key, "expected a non-negative integer, got '" + std::string(kv.value) + "'");
    }
    if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
      fail(kv.key, "value " + std::string(kv.value) + " is outside [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    }
    return v;
  }

  float number(const KeyValue& kv, double lo, double hi) const {
    double v = 0.0;
    const char* end = kv.value.data() + kv.value.size();
    const auto [ptr, ec] = std::from_chars(kv.value.data(), end, v);
    if (kv.value.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
      fail(kv.key, "expected a finite number, got '" + std::string(kv.value) + "'");
    }
    if (v < lo || v > hi) {
      fail(kv.key, "value " + std::string(kv.value) + " is outside [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    }
    return static_cast<float>(v);
  }

  bool flag(const KeyValue& kv) const {
    if (kv.value == "1" || kv.value == "true") return true;
    if (kv.value == "0" || kv.value == "false") return false;
    fail(kv.key, "expected 0, 1, true or false, got '" + std::string(kv.value) + "'");
  }

  [[noreturn]] void unknown(const KeyValue& kv, std::string_view name, std::string_view known) const {
    fail(kv.key, "unknown key '" + std::string(kv.key) + "' for generator " + std::string(name) +
                     " (known keys: " + std::string(known) + ")");
  }

  /// Splits "k=v,k=v" (empty = no keys); rejects empty keys, missing '=' and duplicates.
  std::vector<KeyValue> pairs(std::string_view list) const {
    std::vector<KeyValue> out;
    if (list.empty()) return out;
    std::size_t pos = 0;
    for (;;) {
      const std::size_t comma = list.find(',', pos);
      const std::string_view item =
          list.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
      const std::size_t eq = item.find('=');
      if (eq == std::string_view::npos || eq == 0) {
        fail("", "expected key=value, got '" + std::string(item) + "'");
      }
      const KeyValue kv{item.substr(0, eq), item.substr(eq + 1)};
      for (const KeyValue& seen : out) {
        if (seen.key == kv.key) fail(kv.key, "key given twice");
      }
      out.push_back(kv);
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
    return out;
  }

 private:
  std::string_view spec_;
};

}  // namespace

Scene generate_scene(std::string_view spec) {
  const SpecParser parser(spec);
  std::string_view body = spec;
  if (body.starts_with(kPrefix)) body.remove_prefix(kPrefix.size());
  const std::size_t colon = body.find(':');
  const std::string_view name = body.substr(0, colon);
  const std::string_view list = colon == std::string_view::npos ? std::string_view{} : body.substr(colon + 1);
  std::vector<KeyValue> kvs = parser.pairs(list);
  // The motion keys belong to generate_motion() (scene_motion.hpp): checked here, not passed on.
  std::erase_if(kvs, [&](const KeyValue& kv) {
    if (kv.key == "moving") return parser.number(kv, 0.0, 1.0) >= 0.0f;
    if (kv.key == "moving_seed") return parser.integer(kv, 0, UINT64_MAX) <= UINT64_MAX;
    return false;
  });
  try {
    if (name == "city") {
      CityParams p;
      for (const KeyValue& kv : kvs) {
        if (kv.key == "n")
          p.objects = parser.integer(kv, 1, kMaxObjects);
        else if (kv.key == "seed")
          p.seed = parser.integer(kv, 0, UINT64_MAX);
        else if (kv.key == "block")
          p.block = parser.number(kv, 1.0, 10000.0);
        else if (kv.key == "street")
          p.street = parser.number(kv, 0.1, 10000.0);
        else if (kv.key == "max_height")
          p.max_height = parser.number(kv, 1.0, 10000.0);
        else
          parser.unknown(kv, name, "n, seed, block, street, max_height");
      }
      if (!(p.street < p.block)) parser.fail("street", "street must be narrower than block");
      return generate_city(p);
    }
    if (name == "rooms") {
      RoomsParams p;
      for (const KeyValue& kv : kvs) {
        if (kv.key == "n")
          p.objects = parser.integer(kv, 1, kMaxObjects);
        else if (kv.key == "seed")
          p.seed = parser.integer(kv, 0, UINT64_MAX);
        else if (kv.key == "rooms")
          p.rooms = parser.integer(kv, 0, 100000);
        else if (kv.key == "room_size")
          p.room_size = parser.number(kv, 2.0, 1000.0);
        else if (kv.key == "wall_height")
          p.wall_height = parser.number(kv, 1.0, 100.0);
        else
          parser.unknown(kv, name, "n, seed, rooms, room_size, wall_height");
      }
      return generate_rooms(p);
    }
    if (name == "scatter") {
      ScatterParams p;
      for (const KeyValue& kv : kvs) {
        if (kv.key == "n")
          p.objects = parser.integer(kv, 1, kMaxObjects);
        else if (kv.key == "seed")
          p.seed = parser.integer(kv, 0, UINT64_MAX);
        else if (kv.key == "clustered")
          p.clustered = parser.flag(kv);
        else if (kv.key == "extent")
          p.extent = parser.number(kv, 0.0, 1e6);
        else
          parser.unknown(kv, name, "n, seed, clustered, extent");
      }
      return generate_scatter(p);
    }
  } catch (const std::invalid_argument& e) {
    // Parameter combinations the generator itself refuses (e.g. too few objects for the rooms).
    parser.fail("", e.what());
  }
  parser.fail("", "unknown generator '" + std::string(name) + "' (known: city, rooms, scatter)");
}

MotionParams motion_params(std::string_view spec) {
  const SpecParser parser(spec);
  std::string_view body = spec;
  if (body.starts_with(kPrefix)) body.remove_prefix(kPrefix.size());
  const std::size_t colon = body.find(':');
  const std::string_view list = colon == std::string_view::npos ? std::string_view{} : body.substr(colon + 1);
  MotionParams p;
  bool own_seed = false;
  for (const KeyValue& kv : parser.pairs(list)) {
    if (kv.key == "moving") p.fraction = parser.number(kv, 0.0, 1.0);
    if (kv.key == "moving_seed") {
      p.seed = parser.integer(kv, 0, UINT64_MAX);
      own_seed = true;
    }
    if (kv.key == "seed" && !own_seed) p.seed = parser.integer(kv, 0, UINT64_MAX);
  }
  return p;
}

}  // namespace cullkit
