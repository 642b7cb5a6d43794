// File names as URI references (RFC 3986), for VRML's url fields and glTF's
// uris: a name with a space, '#', '%', '?' or non-ASCII bytes is a valid
// relative reference once every byte outside the unreserved set is
// percent-encoded ("scene #2.png" -> "scene%20%232.png"); readers decode it
// back before they open the file.
#pragma once
#include <string>

namespace lumitex {

inline std::string uri_encode(const std::string& name) {
  static const char hex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : name) {
    const bool unreserved = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                            c == '.' || c == '_' || c == '~' || c == '/';
    if (unreserved) {
      out += char(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

// %XX sequences become their bytes; a '%' not followed by two hex digits stays.
inline std::string uri_decode(const std::string& s) {
  auto value = [](char c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
  };
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && value(s[i + 1]) >= 0 && value(s[i + 2]) >= 0) {
      out += char(value(s[i + 1]) * 16 + value(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace lumitex
