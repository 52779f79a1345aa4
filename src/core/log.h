// Console logging with levels and a global quiet switch (CI).
//
//   dtcl::log::info("loaded ", n, " samples");
//   dtcl::log::set_level(dtcl::log::Level::kWarn);   // --quiet
#pragma once

#include <string>

#include "core/error.h"

namespace dtcl::log {

enum class Level { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

void set_level(Level level);
Level level();
/// True when progress bars and info lines should be drawn.
bool verbose();
/// Writes one line to stderr with a level tag; thread-safe.
void write(Level level, const std::string& line);

template <typename... Args>
void debug(Args&&... args) {
  if (level() <= Level::kDebug) write(Level::kDebug, detail::str_cat(args...));
}
template <typename... Args>
void info(Args&&... args) {
  if (level() <= Level::kInfo) write(Level::kInfo, detail::str_cat(args...));
}
template <typename... Args>
void warn(Args&&... args) {
  if (level() <= Level::kWarn) write(Level::kWarn, detail::str_cat(args...));
}
template <typename... Args>
void error(Args&&... args) {
  write(Level::kError, detail::str_cat(args...));
}

}  // namespace dtcl::log
