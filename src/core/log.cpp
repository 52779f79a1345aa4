#include "core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace dtcl::log {
namespace {
std::atomic<int> g_level{static_cast<int>(Level::kInfo)};
std::mutex g_mutex;

const char* tag(Level level) {
  switch (level) {
    case Level::kDebug: return "[debug] ";
    case Level::kInfo: return "";
    case Level::kWarn: return "warning: ";
    case Level::kError: return "error: ";
  }
  return "";
}
}  // namespace

void set_level(Level level) { g_level = static_cast<int>(level); }
Level level() { return static_cast<Level>(g_level.load()); }
bool verbose() { return level() <= Level::kInfo; }

void write(Level lvl, const std::string& line) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s%s\n", tag(lvl), line.c_str());
  std::fflush(stderr);
}

}  // namespace dtcl::log
