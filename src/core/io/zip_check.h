// Integrity of a zip archive (torch.save files and dtcl checkpoints are zip
// archives of stored entries): reads the central directory (zip64 too),
// checks each entry's local header against it and recomputes each entry's
// CRC-32 against the stored one. libtorch's reader skips that check, so a
// flipped bit in a tensor would otherwise load without a word.
//
//   auto damaged = io::check_zip("model.ckpt");
//   if (!damaged.empty()) log::error(io::describe_zip_damage(damaged, nullptr));
//
// Not checked: bytes that nothing reads (the central header's "version made
// by", file attributes and comments, and the contents of extra fields such
// as torch's alignment padding).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dtcl::io {

struct ZipEntry {
  std::string name;
  uint32_t crc = 0;  ///< CRC-32 stored in the central directory
  uint64_t compressed_size = 0;
  uint64_t size = 0;           ///< uncompressed
  uint64_t header_offset = 0;  ///< of the local header
  uint16_t method = 0;         ///< 0 stored, 8 deflate
};

struct ZipDamage {
  std::string entry;  ///< entry name, or "central directory"
  std::string what;   ///< e.g. "CRC-32 0x1234abcd, stored 0x1234abcc"
  /// Set when the data was read whole but its CRC-32 differs from the stored
  /// one: the CRC-32 of the bytes as they are (which a reader loaded).
  bool crc_mismatch = false;
  uint32_t computed_crc = 0;
};

/// The entries of the central directory of `path`, in directory order.
/// Throws dtcl::Error(kIo, path) if the file cannot be read and
/// dtcl::Error(kData, path) if it has no readable central directory.
std::vector<ZipEntry> read_zip_directory(const std::string& path);

/// Every damaged entry of `path` (empty: intact). A directory that cannot
/// be parsed is one damage record for "central directory". Throws
/// dtcl::Error(kIo, path) only if the file cannot be opened.
std::vector<ZipDamage> check_zip(const std::string& path);

/// "entry 'a' (what it holds): what; entry 'b': what" for the first three
/// damaged entries and a count of the rest; `holds(d)` may return "" to
/// leave out the parenthesis (null: none).
std::string describe_zip_damage(const std::vector<ZipDamage>& damaged,
                                const std::function<std::string(const ZipDamage&)>& holds);

}  // namespace dtcl::io
