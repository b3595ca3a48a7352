// URIs of buffers and images (docs/gltf.md, "Safe loading"): they resolve inside the scene's
// folder only, after percent-decoding exactly as tinygltf decodes them, with symlinks followed
// (std::filesystem::weakly_canonical) and compared component by component against the folder's
// canonical path. data: URIs (RFC 2397, gltf_data_uri.cpp) are validated and charged against the
// memory budget before anything decodes them (buffers in forms tinygltf misreads are handed on
// as canonical base64, images never reach tinygltf); external buffers are stat'ed and counted as
// input (the budget grows with them) before tinygltf reads them.
#include "gltf_internal.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <system_error>

namespace cullkit::gltf_detail {

namespace {

/// What tinygltf does to a URI before opening it (dlib::urldecode: '+' is a space, %XX a byte).
std::string percent_decode(const std::string& uri) {
  const auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;  // as tinygltf: a non-hex digit counts as 0
  };
  std::string out;
  out.reserve(uri.size());
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '+') {
      out += ' ';
    } else if (uri[i] == '%' && uri.size() > i + 2) {
      out += static_cast<char>((hex(uri[i + 1]) << 4) | hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

/// The canonical scene folder (the current directory for an empty base).
std::filesystem::path canonical_folder(const std::filesystem::path& base) {
  std::error_code ec;
  const std::filesystem::path folder = base.empty() ? std::filesystem::path(".") : base;
  std::filesystem::path c = std::filesystem::weakly_canonical(folder, ec);
  if (ec) c = std::filesystem::absolute(folder, ec).lexically_normal();
  return c;
}

/// Decoded bytes of a data: URI tinygltf decodes (its data URIs are all base64: 3/4 of the
/// payload's length).
std::uint64_t data_uri_decoded_bytes(const std::string& uri) {
  const std::size_t comma = uri.find(',');
  if (comma == std::string::npos) return 0;
  return (uri.size() - comma - 1) / 4 * 3 + 3;
}

/// A trusted absolute URI (allow_outside_uris) as tinygltf can open it: tinygltf joins every URI
/// to the base folder, so it is rewritten relative to that folder (percent-encoding the two
/// characters tinygltf decodes). nullopt when no rewrite is needed.
std::optional<std::string> trusted_absolute_as_relative(const std::string& uri, const LoadContext& ctx) {
  const std::filesystem::path decoded(percent_decode(uri));
  if (!ctx.options.allow_outside_uris || ctx.base_dir.empty() || !decoded.is_absolute()) return std::nullopt;
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::absolute(ctx.base_dir, ec);
  if (ec) return std::nullopt;
  std::string out;
  for (const char c : decoded.lexically_relative(base).generic_string()) {
    if (c == '%') {
      out += "%25";
    } else if (c == '+') {
      out += "%2B";
    } else {
      out += c;
    }
  }
  return out;
}

/// 8 bytes of PNG signature: the stand-in for an image that must not be opened (the image
/// callback accepts it without a warning of its own).
constexpr const char* kImageStandIn = "data:image/png;base64,iVBORw0KGgo=";

/// A buffer's data: URI: RFC 2397 with the media type glTF requires for buffers. Forms tinygltf
/// misreads (other spellings, parameters, percent-encoded or unpadded data) are decoded here and
/// replaced by the canonical base64 form; returns true then.
bool rewrite_buffer_data_uri(nlohmann::json& uri, const std::string& path, LoadContext& ctx) {
  const std::string& text = uri.get_ref<const std::string&>();
  const auto parsed = parse_data_uri(text);
  if (!parsed) ctx.fail(path, "malformed data: URI (RFC 2397: data:[<mediatype>][;base64],<data>)");
  if (parsed->media_type != "application/octet-stream" && parsed->media_type != "application/gltf-buffer") {
    ctx.fail(path,
             "a buffer's data: URI must have media type application/octet-stream or "
             "application/gltf-buffer, not '" +
                 parsed->media_type + "'");
  }
  if (tinygltf_reads_as_is(text)) {
    ctx.charge(data_uri_decoded_bytes(text) + text.size(), path, "decoding the data: URI");
    return false;
  }
  // Our decode, the canonical text, and tinygltf's decode of it.
  const std::uint64_t payload = parsed->payload.size();
  ctx.charge(payload + (payload / 3 + 1) * 4 + 64 + payload, path, "decoding the data: URI");
  std::vector<unsigned char> bytes;
  bytes.reserve(parsed->payload.size());
  std::size_t decoded = 0;
  if (!decode_data_uri(*parsed, &bytes, decoded)) {
    ctx.fail(path, std::string("malformed data: URI payload (") +
                       (parsed->base64 ? "not base64" : "bad % escape") + ")");
  }
  uri = base64_data_uri(bytes);
  return true;
}

/// An image's data: URI: any media type loads (images are never decoded), but the URI must be
/// well formed; a media type or content that is not PNG or JPEG is a warning.
void check_image_data_uri(const std::string& text, const std::string& path, const std::string& image_path,
                          LoadContext& ctx) {
  const auto parsed = parse_data_uri(text);
  if (!parsed) ctx.fail(path, "malformed data: URI (RFC 2397: data:[<mediatype>][;base64],<data>)");
  ctx.charge(parsed->payload.size(), path, "decoding the data: URI");
  std::vector<unsigned char> bytes;
  std::size_t decoded = 0;
  if (!decode_data_uri(*parsed, &bytes, decoded)) {
    ctx.fail(path, std::string("malformed data: URI payload (") +
                       (parsed->base64 ? "not base64" : "bad % escape") + ")");
  }
  if (parsed->media_type != "image/png" && parsed->media_type != "image/jpeg") {
    ctx.warn(path, "media type '" + parsed->media_type + "' is not image/png or image/jpeg; texture ignored");
  } else if (!is_png_or_jpeg(bytes.data(), bytes.size())) {
    ctx.warn(image_path, "not a PNG or JPEG image; texture ignored (geometry unaffected)");
  }
}

}  // namespace

bool is_png_or_jpeg(const unsigned char* bytes, std::size_t size) noexcept {
  const bool png = size >= 8 && std::memcmp(bytes, "\x89PNG\r\n\x1a\n", 8) == 0;
  const bool jpeg = size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
  return png || jpeg;
}

bool inside_folder(const std::filesystem::path& file, const std::filesystem::path& folder) {
  std::error_code ec;
  std::filesystem::path f = std::filesystem::weakly_canonical(file, ec);
  if (ec) return false;
  const std::filesystem::path d = canonical_folder(folder);
  auto fi = f.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++fi) {
    if (di->empty()) continue;  // a trailing separator of the folder
    if (fi == f.end() || *fi != *di) return false;
  }
  return true;
}

std::optional<std::filesystem::path> resolve_uri(const std::string& uri, const LoadContext& ctx,
                                                 std::string& why) {
  const std::filesystem::path decoded(percent_decode(uri));
  const std::filesystem::path folder = ctx.base_dir.empty() ? std::filesystem::path(".") : ctx.base_dir;
  if (ctx.options.allow_outside_uris) return folder / decoded;
  if (decoded.has_root_directory() || decoded.has_root_name()) {
    why = "is an absolute path";
    return std::nullopt;
  }
  const std::filesystem::path full = folder / decoded;
  if (!inside_folder(full, folder)) {
    why = "leaves the scene's folder";
    return std::nullopt;
  }
  return full;
}

bool check_uris(nlohmann::json& root, LoadContext& ctx) {
  constexpr const char* kOptIn =
      " (for trusted files: GltfLoadOptions::allow_outside_uris, --allow-outside-uris)";
  bool changed = false;
  if (auto buffers = root.find("buffers"); buffers != root.end()) {
    for (std::size_t i = 0; i < buffers->size(); ++i) {
      const auto uri = (*buffers)[i].find("uri");
      if (uri == (*buffers)[i].end()) continue;
      const std::string path = json_path("buffers", i) + ".uri";
      const std::string& text = uri->get_ref<const std::string&>();
      if (is_data_uri(text)) {
        if (rewrite_buffer_data_uri(*uri, path, ctx)) changed = true;
        continue;
      }
      std::string why;
      const auto file = resolve_uri(text, ctx, why);
      if (!file) ctx.fail(path, "the buffer's URI " + why + "; refused" + kOptIn);
      if (const auto relative = trusted_absolute_as_relative(text, ctx)) {
        *uri = *relative;
        changed = true;
      }
      std::error_code ec;
      if (std::filesystem::is_regular_file(*file, ec)) {
        const std::uint64_t size = std::filesystem::file_size(*file, ec);
        if (!ec) {
          ctx.add_input(size);
          ctx.charge(size, path, "reading the buffer file");
        }
      }
    }
  }
  if (auto images = root.find("images"); images != root.end()) {
    for (std::size_t i = 0; i < images->size(); ++i) {
      auto uri = (*images)[i].find("uri");
      if (uri == (*images)[i].end()) continue;
      const std::string path = json_path("images", i) + ".uri";
      const std::string text = uri->get<std::string>();
      if (is_data_uri(text)) {
        check_image_data_uri(text, path, json_path("images", i), ctx);
        *uri = kImageStandIn;  // never decoded by tinygltf
        changed = true;
        continue;
      }
      std::string why;
      const auto file = resolve_uri(text, ctx, why);
      if (!file) {
        // The same words whether or not the file exists: nothing outside the folder is probed.
        ctx.warn(path, "the image's URI " + why + "; not opened" + kOptIn);
        *uri = kImageStandIn;
        changed = true;
        continue;
      }
      // Images are never decoded: the first bytes tell PNG or JPEG, and tinygltf gets the
      // stand-in instead of reading the whole file.
      std::error_code ec;
      std::ifstream in;
      if (std::filesystem::is_regular_file(*file, ec)) in.open(*file, std::ios::binary);
      if (!in.is_open()) {
        ctx.warn(path, "image file not found or unreadable; texture ignored (geometry unaffected)");
      } else {
        unsigned char head[8] = {};
        in.read(reinterpret_cast<char*>(head), sizeof head);
        if (!is_png_or_jpeg(head, static_cast<std::size_t>(in.gcount()))) {
          ctx.warn(json_path("images", i), "not a PNG or JPEG image; texture ignored (geometry unaffected)");
        }
      }
      *uri = kImageStandIn;
      changed = true;
    }
  }
  return changed;
}

}  // namespace cullkit::gltf_detail
