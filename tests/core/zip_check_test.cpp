// CRC-32 against the standard check value, and the zip integrity check on
// small archives built here byte by byte: intact, a flipped data byte, a
// damaged local header, a damaged central directory, a truncated file.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/io/crc32.h"
#include "core/io/zip_check.h"
#include "test_paths.h"

namespace dtcl::io {
namespace {

void put(std::string& s, uint64_t v, int n) {
  for (int k = 0; k < n; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xFF));
}

struct Entry {
  std::string name, data;
};

/// A zip archive of stored entries, as PyTorchStreamWriter writes them.
std::string make_zip(const std::vector<Entry>& entries) {
  std::string out, cd;
  for (const Entry& e : entries) {
    const uint32_t crc = crc32(e.data.data(), e.data.size());
    const uint64_t offset = out.size();
    put(out, 0x04034b50, 4);
    put(out, 20, 2);  // version needed
    put(out, 0, 2);   // flags
    put(out, 0, 2);   // stored
    put(out, 0, 4);   // time, date
    put(out, crc, 4);
    put(out, e.data.size(), 4);
    put(out, e.data.size(), 4);
    put(out, e.name.size(), 2);
    put(out, 0, 2);
    out += e.name + e.data;
    put(cd, 0x02014b50, 4);
    put(cd, 20, 2);
    put(cd, 20, 2);
    put(cd, 0, 2);
    put(cd, 0, 2);
    put(cd, 0, 4);
    put(cd, crc, 4);
    put(cd, e.data.size(), 4);
    put(cd, e.data.size(), 4);
    put(cd, e.name.size(), 2);
    put(cd, 0, 2);  // extra
    put(cd, 0, 2);  // comment
    put(cd, 0, 2);  // disk
    put(cd, 0, 2);  // internal attributes
    put(cd, 0, 4);  // external attributes
    put(cd, offset, 4);
    cd += e.name;
  }
  const uint64_t cd_offset = out.size();
  out += cd;
  put(out, 0x06054b50, 4);
  put(out, 0, 4);
  put(out, entries.size(), 2);
  put(out, entries.size(), 2);
  put(out, cd.size(), 4);
  put(out, cd_offset, 4);
  put(out, 0, 2);
  return out;
}

std::string write(const std::string& dir, const std::string& name, const std::string& bytes) {
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

const std::vector<Entry> kEntries = {{"arch/data.pkl", "pickled record"},
                                     {"arch/data/0", "0123456789abcdef"}};

TEST(Crc32, MatchesTheStandardCheckValue) {
  // The CRC-32 check value of the ASCII digits 1..9 (ISO-HDLC / zip).
  EXPECT_EQ(crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(crc32("", 0), 0u);
  // Incremental and combined forms agree with the one-shot one.
  EXPECT_EQ(crc32("6789", 4, crc32("12345", 5)), 0xCBF43926u);
  EXPECT_EQ(crc32_combine(crc32("12345", 5), crc32("6789", 4), 4), 0xCBF43926u);
}

TEST(ZipCheck, IntactArchiveListsItsEntries) {
  const std::string dir = test::make_temp_dir("zip_ok");
  const std::string path = write(dir, "a.zip", make_zip(kEntries));
  EXPECT_TRUE(check_zip(path).empty());
  const auto entries = read_zip_directory(path);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[1].name, "arch/data/0");
  EXPECT_EQ(entries[1].size, 16u);
  // Local header 0: 30 bytes + 13 name + 14 data = 57.
  EXPECT_EQ(entries[1].header_offset, 57u);
}

TEST(ZipCheck, FlippedDataByteNamesTheEntryAndBothCrcs) {
  const std::string dir = test::make_temp_dir("zip_flip");
  std::string bytes = make_zip(kEntries);
  bytes[57 + 30 + 11 + 5] ^= 0x01;  // '5' -> '4' in arch/data/0
  const auto d = check_zip(write(dir, "a.zip", bytes));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "arch/data/0");
  char want[80];
  std::snprintf(want, sizeof(want), "CRC-32 0x%08x, stored 0x%08x", crc32("0123446789abcdef", 16),
                crc32("0123456789abcdef", 16));
  EXPECT_EQ(d[0].what, want);
  EXPECT_TRUE(d[0].crc_mismatch);
  EXPECT_EQ(d[0].computed_crc, crc32("0123446789abcdef", 16));
  EXPECT_EQ(describe_zip_damage(d, [](const ZipDamage&) { return std::string("tensor 'w'"); }),
            std::string("entry 'arch/data/0' (tensor 'w'): ") + want);
}

TEST(ZipCheck, DamagedLocalHeaderIsNamed) {
  const std::string dir = test::make_temp_dir("zip_local");
  std::string name_flip = make_zip(kEntries);
  name_flip[57 + 30 + 5] = 'X';  // arch/data/0 -> arch/Xata/0 in its local header
  auto d = check_zip(write(dir, "name.zip", name_flip));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "arch/data/0");
  EXPECT_EQ(d[0].what, "local header names it 'arch/Xata/0'");
  EXPECT_FALSE(d[0].crc_mismatch);

  std::string sig_flip = make_zip(kEntries);
  sig_flip[0] = 'Q';  // local header signature of entry 0
  d = check_zip(write(dir, "sig.zip", sig_flip));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "arch/data.pkl");
  EXPECT_EQ(d[0].what, "local header is damaged (no signature at offset 0)");

  std::string crc_flip = make_zip(kEntries);
  crc_flip[14] ^= 0x80;  // local header CRC of entry 0
  d = check_zip(write(dir, "crc.zip", crc_flip));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "arch/data.pkl");
  EXPECT_NE(d[0].what.find("local header CRC-32 0x"), std::string::npos) << d[0].what;
}

TEST(ZipCheck, DamagedCentralDirectoryIsNamed) {
  const std::string dir = test::make_temp_dir("zip_central");
  const std::string good = make_zip(kEntries);
  const size_t cd = 57 + 30 + 11 + 16;  // the central directory's offset
  std::string crc_flip = good;
  crc_flip[cd + 46 + 13 + 16] ^= 0x01;  // stored CRC of entry 1 in its central header
  auto d = check_zip(write(dir, "crc.zip", crc_flip));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "arch/data/0");
  EXPECT_NE(d[0].what.find("local header CRC-32"), std::string::npos) << d[0].what;

  std::string sig_flip = good;
  sig_flip[cd] = 'Q';
  d = check_zip(write(dir, "sig.zip", sig_flip));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "central directory");
  EXPECT_EQ(d[0].what, "central header 0 is damaged");
}

TEST(ZipCheck, TruncatedOrForeignFileIsACentralDirectoryError) {
  const std::string dir = test::make_temp_dir("zip_trunc");
  const std::string good = make_zip(kEntries);
  const std::string path = write(dir, "t.zip", good.substr(0, good.size() / 2));
  const auto d = check_zip(path);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].entry, "central directory");
  DTCL_EXPECT_THROW_WITH(read_zip_directory(path),
                         path +
                             ": damaged zip archive: no end-of-central-directory record "
                             "(truncated or not a zip archive)");
  DTCL_EXPECT_THROW_WITH(check_zip(dir + "/none.zip"), dir + "/none.zip: cannot open the file");
}

}  // namespace
}  // namespace dtcl::io
