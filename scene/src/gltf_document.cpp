// tinygltf over the prepared document: images are accepted without decoding (culling needs no
// texels), file access goes through size-bounded callbacks, and tinygltf's messages become
// LoadError or warnings.
#include "gltf_internal.hpp"

#include <cstring>
#include <sstream>
#include <system_error>

namespace cullkit::gltf_detail {

namespace {

/// State the tinygltf callbacks need (passed as their user pointer).
struct CallbackState {
  LoadContext* ctx;
};

bool accept_image_without_decoding(tinygltf::Image* image, const int image_index, std::string* /*err*/,
                                   std::string* /*warn*/, int /*req_width*/, int /*req_height*/,
                                   const unsigned char* bytes, int size, void* user) {
  auto* state = static_cast<CallbackState*>(user);
  if (!is_png_or_jpeg(bytes, size > 0 ? static_cast<std::size_t>(size) : 0)) {
    state->ctx->warn(json_path("images", static_cast<std::size_t>(image_index)),
                     "not a PNG or JPEG image; texture ignored (geometry unaffected)");
  }
  image->width = 0;
  image->height = 0;
  image->component = 0;
  image->image.clear();  // never decoded: nothing is kept
  return true;
}

/// Whether tinygltf may open `path`: inside the scene's folder unless allow_outside_uris.
/// check_uris() refused every URI that leaves the folder already; this also covers tinygltf's
/// fallback of looking for a missing file in the current directory.
bool may_open(const std::string& path, const LoadContext& ctx) {
  return ctx.options.allow_outside_uris || inside_folder(path, ctx.base_dir);
}

bool file_exists(const std::string& path, void* user) {
  auto* state = static_cast<CallbackState*>(user);
  std::error_code ec;
  return may_open(path, *state->ctx) && std::filesystem::is_regular_file(path, ec);
}

std::string expand_file_path(const std::string& path, void* /*user*/) {
  return path;
}  // no shell expansion

bool read_whole_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto* state = static_cast<CallbackState*>(user);
  if (!may_open(path, *state->ctx)) {
    if (err != nullptr) *err += "outside the scene's folder\n";
    return false;
  }
  try {
    *out = read_file_bounded(path, state->ctx->options.max_file_bytes, *state->ctx);
    return true;
  } catch (const LoadError& e) {
    if (err != nullptr) *err += e.reason() + "\n";
    return false;
  }
}

bool refuse_write(std::string* err, const std::string& /*path*/, const std::vector<unsigned char>& /*data*/,
                  void* /*user*/) {
  if (err != nullptr) *err += "the loader does not write files\n";
  return false;
}

/// A GLB holding exactly the prepared JSON and the original BIN chunk (what tinygltf expects).
std::vector<unsigned char> rebuild_glb(const PreparedDocument& doc) {
  const auto put_u32 = [](std::vector<unsigned char>& v, std::uint32_t x) {
    const std::size_t at = v.size();
    v.resize(at + 4);
    std::memcpy(v.data() + at, &x, 4);
  };
  const std::size_t json_padded = (doc.json_text.size() + 3) / 4 * 4;
  const std::size_t bin_padded = (doc.bin.size() + 3) / 4 * 4;
  const std::size_t total = 12 + 8 + json_padded + (doc.has_bin ? 8 + bin_padded : 0);
  std::vector<unsigned char> glb;
  glb.reserve(total);
  put_u32(glb, 0x46546C67u);
  put_u32(glb, 2);
  put_u32(glb, static_cast<std::uint32_t>(total));
  put_u32(glb, static_cast<std::uint32_t>(json_padded));
  put_u32(glb, 0x4E4F534Au);
  glb.insert(glb.end(), doc.json_text.begin(), doc.json_text.end());
  glb.resize(12 + 8 + json_padded, ' ');
  if (doc.has_bin) {
    put_u32(glb, static_cast<std::uint32_t>(bin_padded));
    put_u32(glb, 0x004E4942u);
    glb.insert(glb.end(), doc.bin.begin(), doc.bin.end());
    glb.resize(total, 0);
  }
  return glb;
}

/// tinygltf separates messages with newlines; keep the first non-empty line as the reason.
std::string first_line(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) return line;
  }
  return "tinygltf refused the file";
}

}  // namespace

tinygltf::Model parse_with_tinygltf(const PreparedDocument& doc, const std::filesystem::path& base_dir,
                                    LoadContext& ctx) {
  CallbackState state{&ctx};
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&accept_image_without_decoding, &state);
  tinygltf::FsCallbacks fs{};
  fs.FileExists = &file_exists;
  fs.ExpandFilePath = &expand_file_path;
  fs.ReadWholeFile = &read_whole_file;
  fs.WriteWholeFile = &refuse_write;
  fs.user_data = &state;
  loader.SetFsCallbacks(fs);

  tinygltf::Model model;
  std::string err;
  std::string warn;
  const std::string base = base_dir.string();
  bool ok = false;
  if (doc.binary) {
    // The rebuilt container, and tinygltf's copy of the BIN chunk into buffer 0.
    ctx.charge(doc.json_text.size() + 2 * doc.bin.size() + 64, "", "rebuilding the GLB container");
    const std::vector<unsigned char> glb = rebuild_glb(doc);
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(), static_cast<unsigned int>(glb.size()),
                                     base, tinygltf::REQUIRE_VERSION);
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, doc.json_text.data(),
                                    static_cast<unsigned int>(doc.json_text.size()), base,
                                    tinygltf::REQUIRE_VERSION);
  }
  if (!ok) ctx.fail("", "tinygltf: " + first_line(err));
  std::istringstream lines(warn);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) ctx.warn("", "tinygltf: " + line);
  }
  return model;
}

std::uint64_t buffer_length(const tinygltf::Model& model, const PreparedDocument& doc,
                            std::size_t i) noexcept {
  if (i < doc.buffer_missing.size() && doc.buffer_missing[i]) return doc.buffer_declared_length[i];
  return model.buffers[i].data.size();
}

}  // namespace cullkit::gltf_detail
