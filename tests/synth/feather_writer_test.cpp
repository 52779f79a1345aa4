// Feather writer: every column type round-trips through the reader, with
// and without LZ4, in one or several record batches, with nulls.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "core/error.h"
#include "data/av2/feather_table.h"
#include "synth/feather_writer.h"
#include "test_paths.h"

namespace dtcl::data::feather {
namespace {

synth::FeatherWriter all_types(int n) {
  std::vector<int8_t> i8;
  std::vector<int16_t> i16;
  std::vector<int32_t> i32;
  std::vector<int64_t> i64;
  std::vector<uint8_t> u8;
  std::vector<uint16_t> u16;
  std::vector<uint32_t> u32;
  std::vector<uint64_t> u64;
  std::vector<float> f32, f16;
  std::vector<double> f64;
  std::vector<std::string> s;
  std::vector<bool> b;
  for (int i = 0; i < n; ++i) {
    i8.push_back(static_cast<int8_t>(i % 256 - 128));
    i16.push_back(static_cast<int16_t>(-i * 3));
    i32.push_back(i * 1000 - 7);
    i64.push_back(int64_t{315966265259836000} + i);
    u8.push_back(static_cast<uint8_t>(i % 251));
    u16.push_back(static_cast<uint16_t>(i * 7));
    u32.push_back(static_cast<uint32_t>(i) * 4000000u);
    u64.push_back(uint64_t{1} << 63 | static_cast<uint64_t>(i));
    f32.push_back(0.25f * static_cast<float>(i) - 3.0f);
    f16.push_back(static_cast<float>(i % 100) * 0.5f - 20.0f);  // exact in binary16
    f64.push_back(1.0 / (i + 1));
    s.push_back(i % 5 == 0 ? "" : "row_" + std::to_string(i));
    b.push_back(i % 3 == 1);
  }
  synth::FeatherWriter w;
  w.add("i8", i8).add("i16", i16).add("i32", i32).add("i64", i64);
  w.add("u8", u8).add("u16", u16).add("u32", u32).add("u64", u64);
  w.add("f32", f32).add_float16("f16", f16).add("f64", f64);
  w.add_strings("s", s).add_bools("b", b);
  return w;
}

void expect_all_types(const FeatherTable& t, int n) {
  ASSERT_EQ(t.num_rows(), n);
  ASSERT_EQ(t.columns().size(), 13u);
  auto i8 = t.column<int8_t>("i8");
  auto i16 = t.column<int16_t>("i16");
  auto i32 = t.column<int32_t>("i32");
  auto i64 = t.column<int64_t>("i64");
  auto u8 = t.column<uint8_t>("u8");
  auto u16 = t.column<uint16_t>("u16");
  auto u32 = t.column<uint32_t>("u32");
  auto u64 = t.column<uint64_t>("u64");
  auto f32 = t.column<float>("f32");
  auto f16 = t.column<float>("f16");
  auto f64 = t.column<double>("f64");
  auto s = t.column<std::string>("s");
  auto b = t.column<bool>("b");
  for (int i = 0; i < n; ++i) {
    size_t k = static_cast<size_t>(i);
    ASSERT_EQ(i8[k], static_cast<int8_t>(i % 256 - 128));
    ASSERT_EQ(i16[k], static_cast<int16_t>(-i * 3));
    ASSERT_EQ(i32[k], i * 1000 - 7);
    ASSERT_EQ(i64[k], int64_t{315966265259836000} + i);
    ASSERT_EQ(u8[k], i % 251);
    ASSERT_EQ(u16[k], static_cast<uint16_t>(i * 7));
    ASSERT_EQ(u32[k], static_cast<uint32_t>(i) * 4000000u);
    ASSERT_EQ(u64[k], uint64_t{1} << 63 | static_cast<uint64_t>(i));
    ASSERT_EQ(f32[k], 0.25f * static_cast<float>(i) - 3.0f);
    ASSERT_EQ(f16[k], static_cast<float>(i % 100) * 0.5f - 20.0f);
    ASSERT_EQ(f64[k], 1.0 / (i + 1));
    ASSERT_EQ(s[k], i % 5 == 0 ? "" : "row_" + std::to_string(i));
    ASSERT_EQ(b[k], i % 3 == 1);
  }
}

TEST(FeatherWriter, RoundTripsEveryTypeUncompressedAndLz4) {
  for (Compression c : {Compression::kNone, Compression::kLz4Frame}) {
    std::vector<uint8_t> bytes = all_types(1000).encode(c);
    FeatherTable t = parse_feather(bytes.data(), bytes.size(), "mem");
    EXPECT_EQ(t.num_batches(), 1);
    EXPECT_EQ(t.compression(), c);
    expect_all_types(t, 1000);
  }
}

TEST(FeatherWriter, SeveralRecordBatches) {
  // 1000 rows in batches of 64: 16 batches, the last one 40 rows; bool and
  // validity bitmaps restart at each batch.
  std::vector<uint8_t> bytes = all_types(1000).encode(Compression::kLz4Frame, 64);
  FeatherTable t = parse_feather(bytes.data(), bytes.size(), "mem");
  EXPECT_EQ(t.num_batches(), 16);
  expect_all_types(t, 1000);
}

TEST(FeatherWriter, LinkedLz4BlocksBeyond64KiB) {
  // 100k int32 values = 400 kB per buffer: several linked 64 KiB blocks.
  std::vector<int32_t> v(100000);
  for (size_t i = 0; i < v.size(); ++i) v[i] = static_cast<int32_t>(i * i % 9973);
  synth::FeatherWriter w;
  w.add("v", v);
  std::vector<uint8_t> bytes = w.encode(Compression::kLz4Frame, 1 << 20);
  FeatherTable t = parse_feather(bytes.data(), bytes.size(), "mem");
  EXPECT_EQ(t.column<int32_t>("v"), v);
}

TEST(FeatherWriter, FileLayoutMatchesArrow) {
  std::vector<uint8_t> bytes = all_types(3).encode(Compression::kNone);
  ASSERT_GT(bytes.size(), 32u);
  EXPECT_EQ(std::memcmp(bytes.data(), "ARROW1\0\0", 8), 0);
  EXPECT_EQ(std::memcmp(bytes.data() + bytes.size() - 6, "ARROW1", 6), 0);
  uint32_t marker;
  std::memcpy(&marker, bytes.data() + 8, 4);
  EXPECT_EQ(marker, 0xFFFFFFFFu);  // schema message continuation
  int32_t footer_len;
  std::memcpy(&footer_len, bytes.data() + bytes.size() - 10, 4);
  // The end-of-stream marker sits right before the footer.
  size_t eos = bytes.size() - 10 - static_cast<size_t>(footer_len) - 8;
  EXPECT_EQ(std::memcmp(bytes.data() + eos, "\xFF\xFF\xFF\xFF\0\0\0\0", 8), 0);
}

TEST(FeatherWriter, NullsRoundTrip) {
  Column c;
  c.name = "d";
  c.type = ColumnType::kFloat64;
  std::vector<double> v = {1.5, 0.0, -2.0, 0.0, 8.0};
  c.values.resize(v.size() * 8);
  std::memcpy(c.values.data(), v.data(), c.values.size());
  c.validity = {1, 0, 1, 0, 1};
  synth::FeatherWriter w;
  w.add_column(c).add_strings("s", {"a", "b", "c", "d", "e"});
  std::vector<uint8_t> bytes = w.encode(Compression::kLz4Frame, 2);
  FeatherTable t = parse_feather(bytes.data(), bytes.size(), "mem");
  const Column& d = t.get("d");
  EXPECT_EQ(d.null_count, 2);
  EXPECT_TRUE(d.is_valid(0));
  EXPECT_FALSE(d.is_valid(1));
  EXPECT_FALSE(d.is_valid(3));
  EXPECT_TRUE(d.is_valid(4));
  EXPECT_EQ(t.column<double>("d"), (std::vector<double>{1.5, 0.0, -2.0, 0.0, 8.0}));
  EXPECT_EQ(t.format_value(d, 1), "null");
  EXPECT_EQ(t.format_value(d, 2), "-2");
  EXPECT_EQ(t.get("s").null_count, 0);
  EXPECT_TRUE(t.get("s").validity.empty());
}

TEST(FeatherWriter, EmptyTableAndFileOnDisk) {
  synth::FeatherWriter w;
  w.add("t", std::vector<int64_t>{}).add_strings("n", {});
  std::string path = test::make_temp_dir("feather_w") + "/empty.feather";
  w.write(path, Compression::kLz4Frame);
  FeatherTable t = read_feather(path);
  EXPECT_EQ(t.num_rows(), 0);
  EXPECT_EQ(t.columns().size(), 2u);
  EXPECT_TRUE(t.column<std::string>("n").empty());
}

TEST(FeatherWriter, RejectsRaggedColumns) {
  synth::FeatherWriter w;
  w.add("a", std::vector<int32_t>{1, 2, 3}).add("b", std::vector<double>{1.0});
  DTCL_EXPECT_THROW_WITH(w.encode(), "b: column has 1 rows, the first column has 3");
}

}  // namespace
}  // namespace dtcl::data::feather
