#pragma once
/// @file
/// Text that comes from outside (file contents, file names, a script's or a plugin's output):
/// the one place that decides whether it is clean, and how it is shown when it is not.
///
/// Clean text is valid UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF)
/// without control characters (U+0000 to U+001F and U+007F; tab neither), so it can go into a
/// log line, a JSON string or an HDF5 string unchanged and reads the same in every reader.
/// Thread safety: pure functions. Not real-time (escape_text and xml_text allocate).

#include <cstddef>
#include <string>
#include <string_view>
#include "fsrl/export.h"

namespace fsrl {

/// True if `s` is valid UTF-8.
FSRL_API bool is_valid_utf8(std::string_view s);

/// Why `s` is not clean text ("byte 3 is not valid UTF-8", "byte 0 is a control character
/// (0x0a)"), or an empty string if it is clean.
FSRL_API std::string text_problem(std::string_view s);

/// `s` as one printable line: bytes of invalid UTF-8, control characters and backslashes as
/// \xNN and \\ (newline as \n, tab kept); valid multi-byte characters are kept. At most
/// `max_bytes` bytes of `s` are shown, followed by "... (N more bytes)".
FSRL_API std::string escape_text(std::string_view s, std::size_t max_bytes = 256);

/// `s` unchanged if it is clean text of at most `max_bytes` bytes, else escape_text(s, max_bytes):
/// for messages that may already be clean (built from escaped parts), so that they are not
/// escaped twice, while anything else is.
FSRL_API std::string shown_text(std::string_view s, std::size_t max_bytes = 1024);

/// `s` as XML character data or an attribute value ('&', '<', '>', '\'' and '"' as entities),
/// for the pictures (SVG) of the simulator and the trainer. Inline, so that parts which do not
/// link the runtime (sim/, with fsrl_error) use it too.
inline std::string xml_text(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '\'': out += "&apos;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// `bytes` in base64 (RFC 4648, with padding), for binary inside a page (the 3-D replays'
/// viewer and frames, a report's pictures). Inline for the same reason as xml_text.
inline std::string base64(std::string_view bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  const auto byte = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[i])); };
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b = byte(i) << 16 | (i + 1 < bytes.size() ? byte(i + 1) << 8 : 0u) |
                       (i + 2 < bytes.size() ? byte(i + 2) : 0u);
    out += kDigits[b >> 18 & 63];
    out += kDigits[b >> 12 & 63];
    out += i + 1 < bytes.size() ? kDigits[b >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[b & 63] : '=';
  }
  return out;
}

}  // namespace fsrl
