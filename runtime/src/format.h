#pragma once
// Number formatting for error messages (internal).

#include <cstdio>
#include <string>

namespace fsrl {

inline std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace fsrl
