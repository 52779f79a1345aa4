// TokenIndex (token → row) and StringArena (stable string storage) behind
// the nuScenes table reader.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "data/nuscenes/string_arena.h"
#include "data/nuscenes/token_index.h"

namespace dtcl::data::nusc {
namespace {

TEST(TokenIndex, FindsEveryTokenAcrossRehashes) {
  StringArena arena;
  TokenIndex ix;
  EXPECT_EQ(ix.find("x"), kNone);  // empty index
  std::vector<std::string_view> toks;
  for (int i = 0; i < 5000; ++i) {  // grows from 16 slots without reserve
    const std::string t = "tok" + std::to_string(i * 7919);
    toks.push_back(arena.add(t));
    ASSERT_TRUE(ix.insert(toks.back(), static_cast<uint32_t>(i)));
  }
  EXPECT_EQ(ix.size(), 5000u);
  for (int i = 0; i < 5000; ++i) ASSERT_EQ(ix.find(toks[i]), static_cast<uint32_t>(i)) << toks[i];
  EXPECT_EQ(ix.find(std::string("tok") + std::to_string(3 * 7919)), 3u);  // by value, not address
  EXPECT_EQ(ix.find("tok1"), kNone);
  EXPECT_EQ(ix.find(""), kNone);
}

TEST(TokenIndex, FirstRowWinsForADuplicate) {
  TokenIndex ix;
  ix.reserve(4);
  EXPECT_TRUE(ix.insert("a", 0));
  EXPECT_FALSE(ix.insert("a", 1));
  EXPECT_TRUE(ix.insert("", 2));  // an empty token is a key like any other
  EXPECT_EQ(ix.find("a"), 0u);
  EXPECT_EQ(ix.find(""), 2u);
  EXPECT_EQ(ix.size(), 2u);
}

TEST(StringArena, ViewsSurviveGrowthAndMoves) {
  StringArena a;
  std::vector<std::string_view> v;
  // 1 888 890 characters: two 1 MiB blocks.
  for (int i = 0; i < 200000; ++i) v.push_back(a.add("row-" + std::to_string(i)));
  const std::string big(3 << 20, 'z');  // a block of its own; the open block stays current
  const std::string_view bv = a.add(big);
  v.push_back(a.add("after-big"));
  EXPECT_EQ(a.capacity_bytes(), size_t{5} << 20);
  StringArena b = std::move(a);
  for (int i = 0; i < 200000; ++i) ASSERT_EQ(v[i], "row-" + std::to_string(i));
  EXPECT_EQ(bv, big);
  EXPECT_EQ(v.back(), "after-big");
  EXPECT_TRUE(b.add("").empty());
}

}  // namespace
}  // namespace dtcl::data::nusc
