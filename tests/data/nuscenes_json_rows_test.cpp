// The streamed table reader (json_rows.h): rows cut into blocks give the
// same rows as a whole-file parse, and every file it cannot cut safely is
// handed back (false) for the whole-file path.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/io/atomic_file.h"
#include "data/nuscenes/json_rows.h"
#include "test_paths.h"

namespace dtcl::data::nusc {
namespace {

struct Read {
  bool ok = false;
  std::vector<std::string> tokens;  ///< "t" of each closed row
};

Read streamed(const std::string& text, size_t block) {
  const std::string path = test::make_temp_dir("json_rows") + "/table.json";
  io::write_file_atomic(path, text);
  Read r;
  std::string t;
  r.ok = for_each_row_streamed(
      path, block,
      [&](std::string_view k, simdjson::ondemand::value v) {
        if (k == "t") t = json::str(v, path, k);
      },
      [&] { r.tokens.push_back(t); });
  return r;
}

TEST(JsonRowsStreamed, BlocksGiveTheRowsInOrder) {
  std::string text = "\n [";
  std::vector<std::string> want;
  for (int i = 0; i < 200; ++i) {
    want.push_back("tok" + std::to_string(i));
    text += (i ? ",\n" : "") + std::string("{\"t\": \"") + want.back() +
            "\", \"v\": [1.5, [2, 3]], \"e\": \"a\\\"b\"}";
  }
  text += "]\n";
  for (size_t block : {size_t{7}, size_t{64}, size_t{1000}, size_t{1} << 20}) {
    const Read r = streamed(text, block);
    EXPECT_TRUE(r.ok) << block;
    EXPECT_EQ(r.tokens, want) << block;
  }
  const Read empty = streamed("[ ]", 2);
  EXPECT_TRUE(empty.ok);
  EXPECT_TRUE(empty.tokens.empty());
}

TEST(JsonRowsStreamed, RowsLongerThanABlock) {
  const std::string long_s(500, 'x');
  const Read r = streamed(
      "[{\"t\":\"a\",\"s\":\"" + long_s + "\"},{\"t\":\"b\",\"s\":\"" + long_s + "\"}]", 16);
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.tokens, (std::vector<std::string>{"a", "b"}));
}

TEST(JsonRowsStreamed, HandsBackWhatItCannotCut) {
  // The block's only "}," is inside a string: the cut chunk has an open string.
  EXPECT_FALSE(
      streamed("[{\"s\":\"aaaa},bbbbbbbbbbbbbbbbbbbbbbbbbbbb\",\"t\":\"x\"},{\"t\":\"y\"}]", 16)
          .ok);
  // The block's last "}," closes a nested object, not a row.
  EXPECT_FALSE(streamed("[{\"a\":[{\"x\":1},{\"x\":2}],\"t\":\"p\"},{\"t\":\"q\"}]", 20).ok);
  EXPECT_FALSE(streamed("{\"t\":\"not an array\"}", 64).ok);
  EXPECT_FALSE(streamed("", 64).ok);
  EXPECT_FALSE(streamed("[{\"t\":\"a\"},{\"t\":", 64).ok);  // truncated
}

}  // namespace
}  // namespace dtcl::data::nusc
