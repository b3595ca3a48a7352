// Reading input bytes and the GLB container (glTF 2.0 spec, section "GLB File Format").
// tinygltf accepts some broken containers (duplicate chunks, unaligned chunks) and refuses valid
// ones (unknown chunk types after BIN), so the container is checked here and handed on rebuilt.
#include "gltf_internal.hpp"

#include <cstring>
#include <fstream>
#include <system_error>

namespace cullkit::gltf_detail {

namespace {

constexpr std::uint32_t kGlbMagic = 0x46546C67u;   // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534Au;  // "JSON"
constexpr std::uint32_t kChunkBin = 0x004E4942u;   // "BIN\0"
constexpr std::size_t kHeaderBytes = 12;
constexpr std::size_t kChunkHeaderBytes = 8;

std::uint32_t read_u32(std::span<const unsigned char> bytes, std::size_t offset) noexcept {
  std::uint32_t v = 0;
  std::memcpy(&v, bytes.data() + offset, sizeof v);  // GLB is little-endian, as is x86-64
  return v;
}

}  // namespace

bool is_glb(std::span<const unsigned char> bytes) noexcept {
  return bytes.size() >= 4 && read_u32(bytes, 0) == kGlbMagic;
}

GlbChunks parse_glb(std::span<const unsigned char> bytes, LoadContext& ctx) {
  if (bytes.size() < kHeaderBytes) ctx.fail("", "GLB: file shorter than the 12-byte header");
  const std::uint32_t version = read_u32(bytes, 4);
  const std::uint32_t length = read_u32(bytes, 8);
  if (version != 2) ctx.fail("", "GLB: unsupported container version " + std::to_string(version));
  if (length < kHeaderBytes + kChunkHeaderBytes) {
    ctx.fail("", "GLB: declared length " + std::to_string(length) + " too small for a JSON chunk");
  }
  if (length > bytes.size()) {
    ctx.fail("", "GLB: declared length " + std::to_string(length) + " exceeds the " +
                     std::to_string(bytes.size()) + " bytes present");
  }
  if (length < bytes.size()) {
    ctx.warn("",
             "GLB: " + std::to_string(bytes.size() - length) + " extra bytes after the container ignored");
  }
  if (length % 4 != 0) ctx.fail("", "GLB: declared length is not a multiple of 4");
  const std::span<const unsigned char> glb = bytes.first(length);

  GlbChunks out;
  bool have_json = false;
  std::size_t offset = kHeaderBytes;
  std::size_t chunk_index = 0;
  while (offset < glb.size()) {
    const std::string where = "GLB chunk " + std::to_string(chunk_index);
    if (glb.size() - offset < kChunkHeaderBytes) ctx.fail("", where + ": truncated chunk header");
    const std::uint32_t chunk_length = read_u32(glb, offset);
    const std::uint32_t chunk_type = read_u32(glb, offset + 4);
    offset += kChunkHeaderBytes;
    if (chunk_length > glb.size() - offset) {
      ctx.fail("",
               where + ": chunk length " + std::to_string(chunk_length) + " runs past the end of the file");
    }
    if (chunk_length % 4 != 0) ctx.fail("", where + ": chunk length is not a multiple of 4");
    const auto data = glb.subspan(offset, chunk_length);
    offset += chunk_length;
    if (chunk_index == 0) {
      if (chunk_type != kChunkJson) ctx.fail("", "GLB: the first chunk is not the JSON chunk");
      if (chunk_length == 0) ctx.fail("", "GLB: empty JSON chunk");
      out.json = std::string_view(reinterpret_cast<const char*>(data.data()), data.size());
      have_json = true;
    } else if (chunk_type == kChunkJson) {
      ctx.fail("", where + ": second JSON chunk");
    } else if (chunk_type == kChunkBin) {
      if (out.has_bin) ctx.fail("", where + ": second BIN chunk");
      if (chunk_index != 1) ctx.fail("", where + ": the BIN chunk must directly follow the JSON chunk");
      out.bin = data;
      out.has_bin = true;
    } else {
      ctx.warn("", where + ": unknown chunk type ignored");
    }
    ++chunk_index;
  }
  if (!have_json) ctx.fail("", "GLB: no JSON chunk");
  return out;
}

std::vector<unsigned char> read_file_bounded(const std::filesystem::path& file, std::uint64_t max_bytes,
                                             const LoadContext& ctx) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) ctx.fail("", "cannot open '" + file.string() + "': not found");
  if (!std::filesystem::is_regular_file(status))
    ctx.fail("", "'" + file.string() + "' is not a regular file");
  const std::uint64_t size = std::filesystem::file_size(file, ec);
  if (ec) ctx.fail("", "cannot read the size of '" + file.string() + "': " + ec.message());
  if (size > max_bytes) {
    ctx.fail("", "'" + file.string() + "' has " + std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(max_bytes));
  }
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  std::ifstream in(file, std::ios::binary);
  if (!in) ctx.fail("", "cannot open '" + file.string() + "'");
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    ctx.fail("", "cannot read '" + file.string() + "'");
  }
  return bytes;
}

}  // namespace cullkit::gltf_detail
