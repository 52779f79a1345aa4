// Paths and helpers shared by every test executable.
#pragma once

#include <string>

namespace dtcl::test {

/// The repository root.
std::string source_dir();
/// `../shared` beside the repository (fixtures, spec); DTCL_SHARED_DIR overrides.
std::string shared_dir();
/// `shared_dir()/fixtures`.
std::string fixtures_dir();
/// "" when the fixture file or directory `path` exists; otherwise the one
/// message a test that needs it fails with: the path, its first missing
/// ancestor, and where the fixtures are looked for.
std::string missing_fixture(const std::string& path);
/// A fresh empty directory under the system temp dir, unique per call.
std::string make_temp_dir(const std::string& tag);

}  // namespace dtcl::test

/// Ends the current test with one failure (missing_fixture's message) when
/// the fixture `path` does not exist; a test that reads ../shared/fixtures
/// starts with it, so a clone without the fixtures neither throws nor crashes.
#define DTCL_REQUIRE_FIXTURE(path)                                    \
  do {                                                                \
    const std::string missing_ = ::dtcl::test::missing_fixture(path); \
    if (!missing_.empty()) GTEST_FAIL() << missing_;                  \
  } while (0)

/// Asserts that `stmt` throws dtcl::Error whose what() equals `text`.
#define DTCL_EXPECT_THROW_WITH(stmt, text)                      \
  do {                                                          \
    bool thrown_ = false;                                       \
    try {                                                       \
      stmt;                                                     \
    } catch (const ::dtcl::Error& e_) {                         \
      thrown_ = true;                                           \
      EXPECT_EQ(std::string(e_.what()), std::string(text));     \
    }                                                           \
    EXPECT_TRUE(thrown_) << "expected dtcl::Error: " << (text); \
  } while (0)

/// Asserts that `stmt` throws `type` (e.g. ::dtcl::Error, c10::Error) whose
/// what() contains `sub`.
#define DTCL_EXPECT_THROW_TYPE_CONTAINS(stmt, type, sub)                                          \
  do {                                                                                            \
    bool thrown_ = false;                                                                         \
    try {                                                                                         \
      stmt;                                                                                       \
    } catch (const type& e_) {                                                                    \
      thrown_ = true;                                                                             \
      EXPECT_NE(std::string(e_.what()).find(sub), std::string::npos) << "message: " << e_.what(); \
    }                                                                                             \
    EXPECT_TRUE(thrown_) << "expected " #type " containing: " << (sub);                           \
  } while (0)

/// Asserts that `stmt` throws dtcl::Error whose what() contains `sub`.
#define DTCL_EXPECT_THROW_CONTAINS(stmt, sub) \
  DTCL_EXPECT_THROW_TYPE_CONTAINS(stmt, ::dtcl::Error, sub)
