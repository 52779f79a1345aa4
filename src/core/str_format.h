// printf into a std::string, for the few places that need a C format
// (fixed widths, %g precision, hex) rather than stream output.
//
//   std::string s = str_format("%08x", crc);          // "0000beef"
//   os << str_format(" %9.4f", ap);
#pragma once

#include <string>

namespace dtcl {

/// The text std::printf(fmt, ...) would print, of any length.
std::string str_format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace dtcl
