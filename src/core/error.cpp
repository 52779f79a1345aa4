#include "core/error.h"

namespace dtcl {

const char* error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kConfig: return "config";
    case ErrorKind::kData: return "data";
    case ErrorKind::kIo: return "io";
    case ErrorKind::kUsage: return "usage";
    case ErrorKind::kRuntime: return "runtime";
  }
  return "error";
}

namespace {
std::string format(const std::string& where, const std::string& message) {
  return where.empty() ? message : where + ": " + message;
}
}  // namespace

Error::Error(ErrorKind kind, std::string where, const std::string& message)
    : std::runtime_error(format(where, message)),
      kind_(kind),
      where_(std::move(where)),
      message_(message) {}

}  // namespace dtcl
