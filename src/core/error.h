// dtcl::Error — the one exception type thrown at the project's boundaries.
//
// Every error caused by user input (a config key, a file, a dataset token)
// is thrown as dtcl::Error carrying *where* it happened, so the CLI can print
// "error: <where>: <message>" and exit non-zero. Inside tensor code use
// TORCH_CHECK for preconditions instead.
//
//   throw dtcl::Error(dtcl::ErrorKind::kData, path, "truncated JPEG");
//   DTCL_CHECK(n > 0, ErrorKind::kConfig, "model.num_queries", "must be > 0, got ", n);
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace dtcl {

enum class ErrorKind {
  kConfig,   ///< a config file, key or value; `where` is the key path or file
  kData,     ///< dataset content; `where` is the file path or token
  kIo,       ///< file system or device I/O; `where` is the path
  kUsage,    ///< command-line usage; `where` is the option
  kRuntime,  ///< anything else detected at run time (non-finite loss, timeout)
};

const char* error_kind_name(ErrorKind kind);

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, std::string where, const std::string& message);

  ErrorKind kind() const { return kind_; }
  /// The key path, file path or token the error is about (may be empty).
  const std::string& where() const { return where_; }
  /// The message without the kind/where prefix.
  const std::string& message() const { return message_; }

 private:
  ErrorKind kind_;
  std::string where_;
  std::string message_;
};

namespace detail {
template <typename... Args>
std::string str_cat(Args&&... args) {
  std::ostringstream os;
  (os << ... << std::forward<Args>(args));
  return os.str();
}
}  // namespace detail

}  // namespace dtcl

/// Throws dtcl::Error(kind, where, message...) when `cond` is false.
#define DTCL_CHECK(cond, kind, where, ...)                                        \
  do {                                                                            \
    if (!(cond)) {                                                                \
      throw ::dtcl::Error((kind), (where), ::dtcl::detail::str_cat(__VA_ARGS__)); \
    }                                                                             \
  } while (0)

/// Unconditionally throws dtcl::Error(kind, where, message...).
#define DTCL_FAIL(kind, where, ...) \
  throw ::dtcl::Error((kind), (where), ::dtcl::detail::str_cat(__VA_ARGS__))
