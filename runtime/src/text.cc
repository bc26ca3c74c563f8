#include "fsrl/text.h"

#include <cstdio>

namespace fsrl {
namespace {

// Length of the valid UTF-8 sequence at s[i], or 0 if the bytes there are not one.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xbf;  // range of the second byte
  if (c >= 0xc2 && c <= 0xdf) {
    n = 2;
  } else if (c >= 0xe0 && c <= 0xef) {
    n = 3;
    if (c == 0xe0) lo = 0xa0;  // no overlong forms
    if (c == 0xed) hi = 0x9f;  // no surrogates
  } else if (c >= 0xf0 && c <= 0xf4) {
    n = 4;
    if (c == 0xf0) lo = 0x90;
    if (c == 0xf4) hi = 0x8f;  // at most U+10FFFF
  } else {
    return 0;
  }
  if (s.size() - i < n) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (b(i + k) < 0x80 || b(i + k) > 0xbf) return 0;
  }
  return n;
}

bool is_control(unsigned char c) { return c < 0x20 || c == 0x7f; }

}  // namespace

bool is_valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_sequence(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string text_problem(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_sequence(s, i);
    if (n == 0) return "byte " + std::to_string(i) + " is not valid UTF-8";
    const auto c = static_cast<unsigned char>(s[i]);
    if (n == 1 && is_control(c)) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      return "byte " + std::to_string(i) + " is a control character (" + hex + ")";
    }
    i += n;
  }
  return {};
}

std::string escape_text(std::string_view s, std::size_t max_bytes) {
  std::string out;
  const std::size_t shown = s.size() < max_bytes ? s.size() : max_bytes;
  out.reserve(shown + 16);
  std::size_t i = 0;
  while (i < shown) {
    const std::size_t n = utf8_sequence(s, i);
    const auto c = static_cast<unsigned char>(s[i]);
    if (n > 1 && i + n <= shown) {
      out.append(s.substr(i, n));
      i += n;
      continue;
    }
    if (n == 1 && c == '\\') {
      out += "\\\\";
    } else if (n == 1 && c == '\n') {
      out += "\\n";
    } else if (n == 1 && (!is_control(c) || c == '\t')) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
    ++i;
  }
  if (s.size() > shown) out += "... (" + std::to_string(s.size() - shown) + " more bytes)";
  return out;
}

std::string shown_text(std::string_view s, std::size_t max_bytes) {
  if (s.size() <= max_bytes && text_problem(s).empty()) return std::string(s);
  return escape_text(s, max_bytes);
}

}  // namespace fsrl
