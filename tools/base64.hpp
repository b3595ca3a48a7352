#pragma once
// RFC 4648 base64 for data: URIs (the HTML report embeds its pictures and video).
#include <string>
#include <string_view>

namespace cullkit::cli {

/// `bytes` as standard base64 with '=' padding, no line breaks.
[[nodiscard]] std::string base64_encode(std::string_view bytes);
/// "data:MIME;base64,..." for `bytes`.
[[nodiscard]] std::string data_uri(std::string_view mime, std::string_view bytes);

}  // namespace cullkit::cli
