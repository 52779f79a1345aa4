// Unit tests of the subcommand argument parser: typo suggestions and the
// numeric getters.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli/args.h"
#include "core/error.h"
#include "test_paths.h"

namespace dtcl::cli {
namespace {

ArgParser make_parser() {
  ArgParser p("demo", "test parser");
  p.option("--frames", "N", "frames", "10");
  p.option("--rate", "R", "rate", "0.5");
  p.option("--a-rather-long-option-name", "X", "long");
  return p;
}

TEST(ArgParser, SuggestsTheClosestOptionWithinThreeEdits) {
  ArgParser p = make_parser();
  DTCL_EXPECT_THROW_WITH(p.parse({"--framse", "3"}),
                         "--framse: unknown option for 'dtcl demo' (did you mean --frames?); "
                         "see dtcl demo --help");
}

TEST(ArgParser, NoSuggestionBeyondThreeEditsEvenForLongOptions) {
  // A config key of this length would get a suggestion (max(3, size / 2));
  // options keep the fixed bound of 3.
  ArgParser p = make_parser();
  DTCL_EXPECT_THROW_WITH(p.parse({"--a-rather-lng-optn-nm", "1"}),
                         "--a-rather-lng-optn-nm: unknown option for 'dtcl demo'; "
                         "see dtcl demo --help");
}

TEST(ArgParser, NumericGettersParseTheWholeValue) {
  ArgParser p = make_parser();
  ASSERT_TRUE(p.parse({"--frames", "7", "--rate", "2.25"}));
  EXPECT_EQ(p.get_int("--frames"), 7);
  EXPECT_DOUBLE_EQ(p.get_double("--rate"), 2.25);
  ArgParser d = make_parser();
  ASSERT_TRUE(d.parse({}));
  EXPECT_EQ(d.get_int("--frames"), 10);
  EXPECT_DOUBLE_EQ(d.get_double("--rate"), 0.5);
}

TEST(ArgParser, NumericGettersNameTheOptionOnBadValues) {
  ArgParser p = make_parser();
  ASSERT_TRUE(p.parse({"--frames", "7x", "--rate", "fast"}));
  DTCL_EXPECT_THROW_WITH(p.get_int("--frames"), "--frames: expected an integer, got '7x'");
  DTCL_EXPECT_THROW_WITH(p.get_double("--rate"), "--rate: expected a number, got 'fast'");
  ArgParser big = make_parser();
  ASSERT_TRUE(big.parse({"--frames", "99999999999"}));
  DTCL_EXPECT_THROW_WITH(big.get_int("--frames"),
                         "--frames: expected an integer, got '99999999999'");
}

}  // namespace
}  // namespace dtcl::cli
