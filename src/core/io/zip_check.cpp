#include "core/io/zip_check.h"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "core/error.h"
#include "core/io/crc32.h"

namespace dtcl::io {
namespace {

constexpr uint32_t kLocalSig = 0x04034b50, kCentralSig = 0x02014b50, kEndSig = 0x06054b50,
                   kEnd64Sig = 0x06064b50, kLocator64Sig = 0x07064b50;
constexpr size_t kLocalLen = 30, kCentralLen = 46, kEndLen = 22, kLocator64Len = 20, kEnd64Len = 56;
constexpr uint32_t kMax32 = 0xFFFFFFFFu;

uint64_t le(const unsigned char* p, int n) {
  uint64_t v = 0;
  for (int k = n - 1; k >= 0; --k) v = (v << 8) | p[k];
  return v;
}

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%08x", v);
  return buf;
}

/// The file, read by absolute offset; every read is bounds-checked.
class File {
 public:
  explicit File(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    DTCL_CHECK(in_.good(), ErrorKind::kIo, path, "cannot open the file");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<uint64_t>(in_.tellg());
  }
  uint64_t size() const { return size_; }
  /// Reads `n` bytes at `offset`; false if they lie (partly) past the end.
  bool read(uint64_t offset, void* out, size_t n) {
    if (offset > size_ || n > size_ - offset) return false;
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(offset));
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    DTCL_CHECK(in_.gcount() == static_cast<std::streamsize>(n), ErrorKind::kIo, path_,
               "read error at offset ", offset);
    return true;
  }

 private:
  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0;
};

/// Thrown inside this file for a directory that cannot be parsed.
struct BadDirectory {
  std::string what;
};

void need(bool ok, const std::string& what) {
  if (!ok) throw BadDirectory{what};
}

/// Zip64 extended information (extra field 0x0001): the 64-bit values of
/// the fields whose 32-bit value is 0xFFFFFFFF, in this order.
void apply_zip64_extra(const unsigned char* extra, size_t len, uint64_t* fields[], int count) {
  size_t pos = 0;
  while (pos + 4 <= len) {
    const auto id = static_cast<uint16_t>(le(extra + pos, 2));
    const auto n = static_cast<size_t>(le(extra + pos + 2, 2));
    need(pos + 4 + n <= len, "extra field runs past its header");
    if (id == 0x0001) {
      size_t q = pos + 4;
      for (int f = 0; f < count; ++f) {
        if (*fields[f] != kMax32) continue;
        need(q + 8 <= pos + 4 + n, "zip64 extra field too short");
        *fields[f] = le(extra + q, 8);
        q += 8;
      }
      return;
    }
    pos += 4 + n;
  }
}

struct Directory {
  std::vector<ZipEntry> entries;
  uint64_t offset = 0;  ///< of the central directory: entry data ends before it
};

Directory parse_directory(File& f) {
  const uint64_t size = f.size();
  need(size >= kEndLen, "file too short for a zip archive");
  // The end record sits in the last 22 + (comment <= 65535) bytes.
  const uint64_t tail_len = std::min<uint64_t>(size, kEndLen + 0xFFFF);
  std::vector<unsigned char> tail(static_cast<size_t>(tail_len));
  f.read(size - tail_len, tail.data(), tail.size());
  int64_t at = -1;
  for (int64_t i = static_cast<int64_t>(tail_len - kEndLen); i >= 0; --i) {
    const unsigned char* p = tail.data() + i;
    if (le(p, 4) == kEndSig && static_cast<uint64_t>(i) + kEndLen + le(p + 20, 2) == tail_len) {
      at = i;
      break;
    }
  }
  need(at >= 0, "no end-of-central-directory record (truncated or not a zip archive)");
  const unsigned char* e = tail.data() + at;
  const uint64_t end_offset = size - tail_len + static_cast<uint64_t>(at);
  uint64_t count = le(e + 10, 2), cd_size = le(e + 12, 4), cd_offset = le(e + 16, 4);
  if (count == 0xFFFF || cd_size == kMax32 || cd_offset == kMax32) {
    need(end_offset >= kLocator64Len, "zip64 locator missing");
    unsigned char loc[kLocator64Len];
    f.read(end_offset - kLocator64Len, loc, sizeof(loc));
    need(le(loc, 4) == kLocator64Sig, "zip64 locator missing");
    unsigned char e64[kEnd64Len];
    need(f.read(le(loc + 8, 8), e64, sizeof(e64)) && le(e64, 4) == kEnd64Sig,
         "zip64 end record missing");
    count = le(e64 + 32, 8);
    cd_size = le(e64 + 40, 8);
    cd_offset = le(e64 + 48, 8);
  }
  need(cd_offset <= end_offset && cd_size <= end_offset - cd_offset,
       "central directory lies outside the file");
  need(count <= cd_size / kCentralLen, "entry count larger than the central directory");
  std::vector<unsigned char> cd(static_cast<size_t>(cd_size));
  f.read(cd_offset, cd.data(), cd.size());
  Directory dir;
  dir.offset = cd_offset;
  size_t pos = 0;
  for (uint64_t k = 0; k < count; ++k) {
    need(pos + kCentralLen <= cd.size() && le(cd.data() + pos, 4) == kCentralSig,
         "central header " + std::to_string(k) + " is damaged");
    const unsigned char* h = cd.data() + pos;
    const auto name_len = static_cast<size_t>(le(h + 28, 2));
    const auto extra_len = static_cast<size_t>(le(h + 30, 2));
    const auto comment_len = static_cast<size_t>(le(h + 32, 2));
    need(pos + kCentralLen + name_len + extra_len + comment_len <= cd.size(),
         "central header " + std::to_string(k) + " runs past the directory");
    ZipEntry z;
    z.name.assign(reinterpret_cast<const char*>(h + kCentralLen), name_len);
    z.method = static_cast<uint16_t>(le(h + 10, 2));
    z.crc = static_cast<uint32_t>(le(h + 16, 4));
    z.compressed_size = le(h + 20, 4);
    z.size = le(h + 24, 4);
    z.header_offset = le(h + 42, 4);
    uint64_t* fields[] = {&z.size, &z.compressed_size, &z.header_offset};
    apply_zip64_extra(h + kCentralLen + name_len, extra_len, fields, 3);
    dir.entries.push_back(std::move(z));
    pos += kCentralLen + name_len + extra_len + comment_len;
  }
  need(pos == cd.size(), "central directory size does not match its entries");
  return dir;
}

/// CRC-32 of an entry's data (inflated if deflated); returns a damage
/// description, or "" if the data matches the directory.
std::string check_data(File& f, const ZipEntry& z, uint64_t data_offset, uint32_t* computed) {
  constexpr size_t kChunk = 4 << 20;
  std::vector<unsigned char> buf(
      std::min<uint64_t>(kChunk, std::max<uint64_t>(z.compressed_size, 1)));
  uint32_t crc = 0;
  uint64_t produced = 0;
  std::unique_ptr<z_stream, void (*)(z_stream*)> inflater(nullptr, [](z_stream* s) {
    inflateEnd(s);
    delete s;
  });
  std::vector<unsigned char> out;
  if (z.method == 8) {
    auto* s = new z_stream{};
    if (inflateInit2(s, -MAX_WBITS) != Z_OK) {
      delete s;
      return "cannot start inflating";
    }
    inflater.reset(s);
    out.resize(kChunk);
  }
  for (uint64_t done = 0; done < z.compressed_size;) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(buf.size(), z.compressed_size - done));
    if (!f.read(data_offset + done, buf.data(), n)) return "data runs past the end of the file";
    done += n;
    if (!inflater) {
      crc = crc32(buf.data(), n, crc);
      produced += n;
      continue;
    }
    z_stream* s = inflater.get();
    s->next_in = buf.data();
    s->avail_in = static_cast<uInt>(n);
    do {
      s->next_out = out.data();
      s->avail_out = static_cast<uInt>(out.size());
      const int rc = inflate(s, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) return "deflate stream is damaged";
      const size_t got = out.size() - s->avail_out;
      crc = crc32(out.data(), got, crc);
      produced += got;
      if (produced > z.size)
        return "inflates to more than the " + std::to_string(z.size) + " bytes the directory says";
      if (rc == Z_STREAM_END) break;
    } while (s->avail_out == 0);
  }
  if (produced != z.size) {
    return "holds " + std::to_string(produced) + " bytes, the directory says " +
           std::to_string(z.size);
  }
  *computed = crc;
  if (crc != z.crc) return "CRC-32 " + hex32(crc) + ", stored " + hex32(z.crc);
  return "";
}

/// Checks one entry's local header against its central record, then its data.
std::string check_entry(File& f, const ZipEntry& z, uint64_t data_limit, uint32_t* computed) {
  if (z.method != 0 && z.method != 8)
    return "unsupported compression method " + std::to_string(z.method);
  if (z.method == 0 && z.compressed_size != z.size) return "stored entry with differing sizes";
  unsigned char h[kLocalLen];
  if (!f.read(z.header_offset, h, sizeof(h)) || le(h, 4) != kLocalSig) {
    return "local header is damaged (no signature at offset " + std::to_string(z.header_offset) +
           ")";
  }
  const auto name_len = static_cast<size_t>(le(h + 26, 2));
  const auto extra_len = static_cast<size_t>(le(h + 28, 2));
  std::vector<unsigned char> var(name_len + extra_len);
  if (!f.read(z.header_offset + kLocalLen, var.data(), var.size()))
    return "local header runs past the end of the file";
  const std::string local_name(reinterpret_cast<const char*>(var.data()), name_len);
  if (local_name != z.name) return "local header names it '" + local_name + "'";
  if (le(h + 8, 2) != z.method) return "local header gives another compression method";
  const bool descriptor = (le(h + 6, 2) & 0x8) != 0;  // sizes and CRC follow the data
  if (!descriptor) {
    uint64_t size = le(h + 22, 4), csize = le(h + 18, 4);
    uint64_t* fields[] = {&size, &csize};
    try {
      apply_zip64_extra(var.data() + name_len, extra_len, fields, 2);
    } catch (const BadDirectory& bad) {
      return "local header: " + bad.what;
    }
    if (le(h + 14, 4) != z.crc) {
      return "local header CRC-32 " + hex32(static_cast<uint32_t>(le(h + 14, 4))) +
             ", central directory " + hex32(z.crc);
    }
    if (size != z.size || csize != z.compressed_size) return "local header gives other sizes";
  }
  const uint64_t data_offset = z.header_offset + kLocalLen + name_len + extra_len;
  if (data_offset > data_limit || z.compressed_size > data_limit - data_offset) {
    return "data overlaps the central directory";
  }
  const std::string data = check_data(f, z, data_offset, computed);
  if (!data.empty() || !descriptor) return data;
  // The data descriptor after the data (libtorch writes one for every
  // entry): optional signature, CRC-32, sizes (8 bytes each in zip64).
  unsigned char dd[24];
  const uint64_t at = data_offset + z.compressed_size;
  const size_t avail = static_cast<size_t>(std::min<uint64_t>(sizeof(dd), data_limit - at));
  if (!f.read(at, dd, avail)) return "data descriptor runs past the end of the file";
  const size_t sig = avail >= 4 && le(dd, 4) == 0x08074b50 ? 4 : 0;
  // 8-byte sizes when the local header carries a zip64 field (miniz adds
  // one for large entries and for entries past the 4 GiB mark).
  bool wide = false;
  for (size_t q = name_len; q + 4 <= var.size(); q += 4 + le(var.data() + q + 2, 2)) {
    wide = wide || le(var.data() + q, 2) == 0x0001;
  }
  const size_t need_len = sig + 4 + (wide ? 16 : 8);
  if (avail < need_len) return "data descriptor overlaps the central directory";
  const auto dd_crc = static_cast<uint32_t>(le(dd + sig, 4));
  const uint64_t dd_csize = le(dd + sig + 4, wide ? 8 : 4);
  const uint64_t dd_size = le(dd + sig + (wide ? 12 : 8), wide ? 8 : 4);
  if (dd_crc != z.crc) {
    return "data descriptor CRC-32 " + hex32(dd_crc) + ", central directory " + hex32(z.crc);
  }
  if (dd_csize != z.compressed_size || dd_size != z.size)
    return "data descriptor gives other sizes";
  return "";
}

}  // namespace

std::vector<ZipEntry> read_zip_directory(const std::string& path) {
  File f(path);
  try {
    return parse_directory(f).entries;
  } catch (const BadDirectory& bad) {
    DTCL_FAIL(ErrorKind::kData, path, "damaged zip archive: ", bad.what);
  }
}

std::vector<ZipDamage> check_zip(const std::string& path) {
  File f(path);
  Directory dir;
  try {
    dir = parse_directory(f);
  } catch (const BadDirectory& bad) {
    return {{"central directory", bad.what}};
  }
  std::vector<ZipDamage> damaged;
  for (const ZipEntry& z : dir.entries) {
    ZipDamage d;
    d.entry = z.name;
    uint32_t computed = z.crc;
    try {
      d.what = check_entry(f, z, dir.offset, &computed);
    } catch (const BadDirectory& bad) {
      d.what = bad.what;
    }
    if (d.what.empty()) continue;
    d.crc_mismatch = computed != z.crc;
    d.computed_crc = computed;
    damaged.push_back(std::move(d));
  }
  return damaged;
}

std::string describe_zip_damage(const std::vector<ZipDamage>& damaged,
                                const std::function<std::string(const ZipDamage&)>& holds) {
  constexpr size_t kShown = 3;
  std::string out;
  for (size_t i = 0; i < damaged.size() && i < kShown; ++i) {
    const ZipDamage& d = damaged[i];
    const std::string h = holds ? holds(d) : std::string();
    out += (i ? "; entry '" : "entry '") + d.entry + "'" + (h.empty() ? "" : " (" + h + ")") +
           ": " + d.what;
  }
  if (damaged.size() > kShown) {
    out += "; and " + std::to_string(damaged.size() - kShown) + " more damaged entries";
  }
  return out;
}

}  // namespace dtcl::io
