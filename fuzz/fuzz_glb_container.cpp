// libFuzzer target for GLB containers. An input that starts with the GLB magic is loaded as it
// is (the container's header and chunk table under mutation). Any other input is wrapped into a
// GLB first, so mutations of JSON seeds reach the loader inside a container whose layout the
// first byte picks (XOR '{': a JSON seed as it is becomes one padded JSON chunk): flags add a BIN
// chunk (its size from the last two bytes), an unknown chunk, a second JSON chunk, unpadded
// lengths, trailing bytes or a wrong declared length. Every input must load or throw LoadError.
#include "fuzz_scene_checks.hpp"

#include <cullkit/scene/gltf_loader.hpp>
#include <cullkit/scene/load_error.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace {

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  std::uint8_t b[4];
  std::memcpy(b, &v, 4);
  out.insert(out.end(), b, b + 4);
}

void put_chunk(std::vector<std::uint8_t>& out, std::uint32_t type, const std::uint8_t* data, std::size_t size,
               bool pad, std::uint8_t fill) {
  const std::size_t padded = pad ? (size + 3) / 4 * 4 : size;
  put_u32(out, static_cast<std::uint32_t>(padded));
  put_u32(out, type);
  out.insert(out.end(), data, data + size);
  out.resize(out.size() + (padded - size), fill);
}

/// A GLB built around the input's bytes (see the file comment).
std::vector<std::uint8_t> wrap(const std::uint8_t* data, std::size_t size) {
  // XOR with '{' so that an unmutated JSON seed gets the plain layout (one padded JSON chunk).
  const auto flags = static_cast<std::uint8_t>(data[0] ^ 0x7Bu);
  std::size_t body_size = size;
  std::size_t bin_size = 0;
  if ((flags & 1u) != 0 && size >= 2) {
    bin_size =
        std::min<std::size_t>(static_cast<std::size_t>(data[size - 2]) << 8 | data[size - 1], size - 2);
    body_size = size - 2;
  }
  const std::size_t json_size = body_size - bin_size;
  const bool pad = (flags & 2u) == 0;
  std::vector<std::uint8_t> out;
  put_u32(out, 0x46546C67u);  // "glTF"
  put_u32(out, 2);
  put_u32(out, 0);  // length, patched below
  put_chunk(out, 0x4E4F534Au, data, json_size, pad, ' ');
  if ((flags & 1u) != 0) put_chunk(out, 0x004E4942u, data + json_size, bin_size, pad, 0);
  if ((flags & 4u) != 0) put_chunk(out, 0x12345678u, data, json_size % 16, true, 0);
  if ((flags & 8u) != 0) put_chunk(out, 0x4E4F534Au, data, json_size, pad, ' ');
  if ((flags & 16u) != 0) out.insert(out.end(), {0, 0, 0, 0});
  auto length = static_cast<std::uint32_t>(out.size());
  if ((flags & 32u) != 0) length += static_cast<std::uint32_t>(flags >> 6) * 4u - 8u;
  std::memcpy(out.data() + 8, &length, 4);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> wrapped;
  if (size == 0) return 0;
  if (size < 4 || std::memcmp(data, "glTF", 4) != 0) {
    wrapped = wrap(data, size);
    data = wrapped.data();
    size = wrapped.size();
  }
  try {
    cullkit::fuzz::check_scene(cullkit::load_gltf_from_memory(data, size, "/nonexistent-cullkit-fuzz",
                                                              "fuzz.glb", cullkit::fuzz::fuzz_options()));
  } catch (const cullkit::LoadError&) {
  }
  return 0;
}
