// data: URIs per RFC 2397 (data:[<mediatype>][;base64],<data>): any media type, parameters,
// base64 or percent-encoded data. tinygltf only knows a fixed list of "data:TYPE;base64,"
// prefixes and treats every other data: URI as a file name, so the loader parses and validates
// them itself and hands tinygltf a canonical base64 form (docs/gltf.md, "Accepting what the
// specification accepts").
#include "gltf_internal.hpp"

#include <algorithm>
#include <cctype>

namespace cullkit::gltf_detail {

namespace {

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

int base64_digit(unsigned char c) noexcept {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// RFC 2045 token characters (media types and parameter names and values).
bool token(std::string_view s) noexcept {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return u > 32 && u < 127 && std::string_view("()<>@,;:\\\"/[]?=").find(c) == std::string_view::npos;
  });
}

}  // namespace

bool is_data_uri(std::string_view uri) noexcept {
  return uri.size() >= 5 && lower(uri.substr(0, 5)) == "data:";
}

std::optional<DataUri> parse_data_uri(std::string_view uri) {
  if (!is_data_uri(uri)) return std::nullopt;
  const std::size_t comma = uri.find(',');
  if (comma == std::string_view::npos) return std::nullopt;
  DataUri out;
  out.payload = uri.substr(comma + 1);
  std::string_view header = uri.substr(5, comma - 5);
  // Parameters after the media type; ";base64" only as the last one.
  std::vector<std::string_view> parts;
  for (std::size_t start = 0;;) {
    const std::size_t semi = header.find(';', start);
    parts.push_back(
        header.substr(start, semi == std::string_view::npos ? std::string_view::npos : semi - start));
    if (semi == std::string_view::npos) break;
    start = semi + 1;
  }
  if (parts.size() > 1 && lower(parts.back()) == "base64") {
    out.base64 = true;
    parts.pop_back();
  }
  if (!parts[0].empty()) {
    const std::size_t slash = parts[0].find('/');
    if (slash == std::string_view::npos || !token(parts[0].substr(0, slash)) ||
        !token(parts[0].substr(slash + 1))) {
      return std::nullopt;
    }
    out.media_type = lower(parts[0]);
  } else if (parts.size() > 1) {
    return std::nullopt;  // parameters need a media type
  } else {
    out.media_type = "text/plain";  // RFC 2397's default
  }
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    if (eq == std::string_view::npos || !token(parts[i].substr(0, eq)) || parts[i].size() == eq + 1) {
      return std::nullopt;
    }
  }
  return out;
}

bool decode_data_uri(const DataUri& uri, std::vector<unsigned char>* out, std::size_t& decoded) {
  decoded = 0;
  // Percent-decoding first (RFC 2397 data is URL-encoded), then base64 when declared.
  const auto byte_at = [&](std::size_t& i, unsigned char& c) {
    if (uri.payload[i] != '%') {
      c = static_cast<unsigned char>(uri.payload[i++]);
      return true;
    }
    if (i + 2 >= uri.payload.size()) return false;
    const int hi = hex_digit(uri.payload[i + 1]);
    const int lo = hex_digit(uri.payload[i + 2]);
    if (hi < 0 || lo < 0) return false;
    c = static_cast<unsigned char>(hi * 16 + lo);
    i += 3;
    return true;
  };
  const auto emit = [&](unsigned char c) {
    if (out != nullptr) out->push_back(c);
    ++decoded;
  };
  std::size_t i = 0;
  if (!uri.base64) {
    while (i < uri.payload.size()) {
      unsigned char c = 0;
      if (!byte_at(i, c)) return false;
      emit(c);
    }
    return true;
  }
  std::uint32_t acc = 0;
  int bits = 0;
  std::size_t digits = 0;
  std::size_t padding = 0;
  while (i < uri.payload.size()) {
    unsigned char c = 0;
    if (!byte_at(i, c)) return false;
    if (c == '=') {
      ++padding;
      continue;
    }
    const int d = base64_digit(c);
    if (d < 0 || padding != 0) return false;  // not base64, or data after the padding
    ++digits;
    acc = (acc << 6) | static_cast<std::uint32_t>(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      emit(static_cast<unsigned char>((acc >> bits) & 0xFFu));
    }
  }
  // A lone digit in the last group encodes no byte; padding (optional) must complete the group.
  if (digits % 4 == 1) return false;
  if (padding != 0 && ((digits + padding) % 4 != 0 || padding > 2)) return false;
  return true;
}

bool tinygltf_reads_as_is(std::string_view uri) noexcept {
  constexpr std::string_view kPrefixes[] = {"data:application/octet-stream;base64,",
                                            "data:application/gltf-buffer;base64,"};
  for (const std::string_view prefix : kPrefixes) {
    if (uri.substr(0, prefix.size()) != prefix) continue;
    const std::string_view data = uri.substr(prefix.size());
    if (data.size() % 4 != 0) return false;
    for (std::size_t i = 0; i < data.size(); ++i) {
      const bool pad_ok =
          data[i] == '=' && i + 2 >= data.size() && (i + 1 == data.size() || data[i + 1] == '=');
      if (base64_digit(static_cast<unsigned char>(data[i])) < 0 && !pad_ok) return false;
    }
    return true;
  }
  return false;
}

std::string base64_data_uri(std::span<const unsigned char> bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out = "data:application/octet-stream;base64,";
  out.reserve(out.size() + (bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t b0 = bytes[i];
    const std::uint32_t b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0u;
    const std::uint32_t b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0u;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kDigits[(v >> 18) & 63u];
    out += kDigits[(v >> 12) & 63u];
    out += i + 1 < bytes.size() ? kDigits[(v >> 6) & 63u] : '=';
    out += i + 2 < bytes.size() ? kDigits[v & 63u] : '=';
  }
  return out;
}

}  // namespace cullkit::gltf_detail
