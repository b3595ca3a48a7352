#pragma once
// Compressed and quantized copies of the shared scenes, made at test time with Debian's gltfpack
// (EXT_meshopt_compression, KHR_mesh_quantization) and draco_transcoder
// (KHR_draco_mesh_compression) into the build tree, never committed. Tests skip a variant with a
// message when its tool is missing.
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace cullkit::test {

/// One way of rewriting a scene.
struct CompressedVariant {
  const char* name;       ///< Label and file-name suffix.
  const char* tool;       ///< Program (gltfpack or draco_transcoder).
  const char* flags;      ///< Extra command-line flags.
  const char* extension;  ///< Extension the output must use ("" for none).
  int position_bits;      ///< Position quantization bits (0: float positions, not quantized).
  bool keeps_structure;   ///< Nodes and meshes preserved one to one (draco_transcoder).
};

/// gltfpack -cc (meshopt + quantization), -c, -cf (compressed with an uncompressed fallback),
/// default (quantization only: integer positions), -vpn (normalized positions), -noq;
/// draco_transcoder at its defaults (11-bit positions). gltfpack's default is 14-bit positions.
inline const std::vector<CompressedVariant>& compressed_variants() {
  static const std::vector<CompressedVariant> v{
      {"meshopt-cc", "gltfpack", "-cc", "EXT_meshopt_compression", 14, false},
      {"meshopt-c", "gltfpack", "-c", "EXT_meshopt_compression", 14, false},
      {"meshopt-cf", "gltfpack", "-cf", "EXT_meshopt_compression", 14, false},  // fallback buffer with data
      {"quantized", "gltfpack", "", "KHR_mesh_quantization", 14, false},
      {"quantized-normalized", "gltfpack", "-vpn", "KHR_mesh_quantization", 14, false},
      {"float", "gltfpack", "-noq", "", 0, false},
      {"draco", "draco_transcoder", "", "KHR_draco_mesh_compression", 11, true},
  };
  return v;
}

/// True when `program` is on PATH.
inline bool have_tool(const char* program) {
  const std::string cmd = std::string("command -v ") + program + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

/// Folder in the build tree for the files test `owner` generates (one per test executable, so
/// tests running in parallel never write the same file).
inline std::filesystem::path compressed_dir(const std::string& owner) {
  std::filesystem::path p = std::filesystem::path(CULLKIT_BINARY_DIR) / "test_data" / "compressed" / owner;
  std::filesystem::create_directories(p);
  return p;
}

/// The JSON chunk of a GLB (or a .gltf's JSON), parsed; empty object on failure.
inline nlohmann::json read_gltf_json(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() >= 20 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    if (20 + static_cast<std::size_t>(length) > bytes.size()) return nlohmann::json::object();
    return nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + length, nullptr, false);
  }
  return nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
}

/// True when the file lists `extension` in extensionsUsed.
inline bool uses_extension(const std::filesystem::path& file, const std::string& extension) {
  const nlohmann::json j = read_gltf_json(file);
  if (!j.is_object() || !j.contains("extensionsUsed")) return false;
  for (const auto& e : j["extensionsUsed"])
    if (e.is_string() && e.get<std::string>() == extension) return true;
  return false;
}

/// Writes `variant` of `input` as `<owner>/<stem>-<variant>.glb`; returns the file, or nullopt with
/// `why` set (tool missing or failing).
inline std::optional<std::filesystem::path> make_compressed(const std::filesystem::path& input,
                                                            const CompressedVariant& variant,
                                                            const std::string& owner, std::string& why) {
  if (!have_tool(variant.tool)) {
    why = std::string(variant.tool) + " not found (Debian packages gltfpack and draco; scripts/setup.sh)";
    return std::nullopt;
  }
  const std::filesystem::path out =
      compressed_dir(owner) / (input.stem().string() + "-" + variant.name + ".glb");
  std::error_code ec;
  std::filesystem::remove(out, ec);
  const std::string cmd = std::string(variant.tool) + " -i '" + input.string() + "' -o '" + out.string() +
                          "' " + variant.flags + " >'" + out.string() + ".log' 2>&1";
  if (std::system(cmd.c_str()) != 0 || !std::filesystem::exists(out)) {
    why = "`" + cmd + "` failed";
    return std::nullopt;
  }
  return out;
}

}  // namespace cullkit::test
