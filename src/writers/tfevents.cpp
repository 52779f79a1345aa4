#include "writers/tfevents.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>

#include "core/error.h"
#include "core/io/atomic_file.h"

namespace dtcl::writers {
namespace {

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    const uint32_t poly = 0x82F63B78u;  // Castagnoli, reflected
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ poly : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

void put_varint(std::string& s, uint64_t v) {
  while (v >= 0x80) {
    s.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  s.push_back(static_cast<char>(v));
}

template <typename T>
void put_le(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // x86-64 / aarch64 are little-endian
  s.append(b, sizeof(T));
}

/// Field key: (field_number << 3) | wire_type.
void put_key(std::string& s, int field, int wire) { put_varint(s, (field << 3) | wire); }

void put_bytes(std::string& s, int field, const std::string& bytes) {
  put_key(s, field, 2);
  put_varint(s, bytes.size());
  s += bytes;
}

double now_seconds() {
  using namespace std::chrono;
  return duration_cast<duration<double>>(system_clock::now().time_since_epoch()).count();
}

// A minimal protobuf reader over one message, enough for Event / Summary.
struct Cursor {
  const std::string& s;
  size_t pos = 0;
  bool done() const { return pos >= s.size(); }
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      DTCL_CHECK(pos < s.size(), ErrorKind::kData, "tfevents", "truncated varint");
      const auto b = static_cast<uint8_t>(s[pos++]);
      v |= static_cast<uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) return v;
    }
    DTCL_FAIL(ErrorKind::kData, "tfevents", "varint too long");
  }
  std::string bytes(size_t n) {
    DTCL_CHECK(pos + n <= s.size(), ErrorKind::kData, "tfevents", "truncated field");
    std::string out = s.substr(pos, n);
    pos += n;
    return out;
  }
  void skip(int wire) {
    if (wire == 0)
      varint();
    else if (wire == 1)
      bytes(8);
    else if (wire == 2)
      bytes(varint());
    else if (wire == 5)
      bytes(4);
    else
      DTCL_FAIL(ErrorKind::kData, "tfevents", "unsupported wire type ", wire);
  }
};

}  // namespace

uint32_t crc32c(const void* data, size_t n) {
  const auto& t = crc_table();
  const auto* p = static_cast<const uint8_t*>(data);
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = t[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

uint32_t masked_crc32c(const void* data, size_t n) {
  const uint32_t c = crc32c(data, n);
  return ((c >> 15) | (c << 17)) + 0xa282ead8u;
}

std::string encode_scalar_event(double wall_time, int64_t step, const std::string& tag,
                                float value) {
  std::string val;  // Summary.Value: tag = 1, simple_value = 2 (float)
  put_bytes(val, 1, tag);
  put_key(val, 2, 5);
  put_le<float>(val, value);
  std::string summary;  // Summary: repeated Value value = 1
  put_bytes(summary, 1, val);
  std::string ev;  // Event: wall_time = 1 (double), step = 2, summary = 5
  put_key(ev, 1, 1);
  put_le<double>(ev, wall_time);
  put_key(ev, 2, 0);
  put_varint(ev, static_cast<uint64_t>(step));
  put_bytes(ev, 5, summary);
  return ev;
}

std::string encode_version_event(double wall_time) {
  std::string ev;  // Event: wall_time = 1, file_version = 3
  put_key(ev, 1, 1);
  put_le<double>(ev, wall_time);
  put_bytes(ev, 3, "brain.Event:2");
  return ev;
}

std::string frame_record(const std::string& payload) {
  std::string r;
  const uint64_t len = payload.size();
  put_le<uint64_t>(r, len);
  put_le<uint32_t>(r, masked_crc32c(r.data(), 8));
  r += payload;
  put_le<uint32_t>(r, masked_crc32c(payload.data(), payload.size()));
  return r;
}

std::vector<TfScalar> read_tfevents_scalars(const std::string& path) {
  const std::string data = io::read_file(path);
  std::vector<TfScalar> out;
  size_t pos = 0;
  while (pos + 12 <= data.size()) {
    uint64_t len;
    uint32_t len_crc;
    std::memcpy(&len, data.data() + pos, 8);
    std::memcpy(&len_crc, data.data() + pos + 8, 4);
    DTCL_CHECK(len_crc == masked_crc32c(data.data() + pos, 8), ErrorKind::kData, path,
               "corrupt record length at byte ", pos);
    if (pos + 12 + len + 4 > data.size()) break;  // torn last record
    const std::string payload = data.substr(pos + 12, len);
    uint32_t crc;
    std::memcpy(&crc, data.data() + pos + 12 + len, 4);
    DTCL_CHECK(crc == masked_crc32c(payload.data(), payload.size()), ErrorKind::kData, path,
               "corrupt record payload at byte ", pos);
    pos += 12 + len + 4;

    double wall = 0;
    int64_t step = 0;
    std::string summary;
    Cursor ev{payload};
    while (!ev.done()) {
      const uint64_t key = ev.varint();
      const int field = static_cast<int>(key >> 3), wire = static_cast<int>(key & 7);
      if (field == 1 && wire == 1)
        std::memcpy(&wall, ev.bytes(8).data(), 8);
      else if (field == 2 && wire == 0)
        step = static_cast<int64_t>(ev.varint());
      else if (field == 5 && wire == 2)
        summary = ev.bytes(ev.varint());
      else
        ev.skip(wire);
    }
    Cursor sm{summary};
    while (!sm.done()) {
      const uint64_t key = sm.varint();
      if ((key >> 3) != 1 || (key & 7) != 2) {
        sm.skip(static_cast<int>(key & 7));
        continue;
      }
      const std::string value = sm.bytes(sm.varint());
      Cursor vc{value};
      TfScalar s;
      s.step = step;
      s.wall_time = wall;
      bool has_value = false;
      while (!vc.done()) {
        const uint64_t k = vc.varint();
        if ((k >> 3) == 1 && (k & 7) == 2) {
          s.tag = vc.bytes(vc.varint());
        } else if ((k >> 3) == 2 && (k & 7) == 5) {
          std::memcpy(&s.value, vc.bytes(4).data(), 4);
          has_value = true;
        } else {
          vc.skip(static_cast<int>(k & 7));
        }
      }
      if (has_value) out.push_back(s);
    }
  }
  return out;
}

TfEventsWriter::TfEventsWriter(const std::string& dir) {
  io::make_dirs(dir);
  char host[256] = "localhost";
  ::gethostname(host, sizeof(host) - 1);
  const double t = now_seconds();
  path_ = dir + "/events.out.tfevents." + std::to_string(static_cast<int64_t>(t)) + "." + host +
          "." + std::to_string(::getpid());
  out_.open(path_, std::ios::binary | std::ios::app);
  DTCL_CHECK(out_.good(), ErrorKind::kIo, path_, "cannot open for writing");
  write_record(encode_version_event(t));
}

void TfEventsWriter::add_scalar(const std::string& tag, double value, int64_t step) {
  write_record(encode_scalar_event(now_seconds(), step, tag, static_cast<float>(value)));
}

void TfEventsWriter::write_record(const std::string& payload) {
  out_ << frame_record(payload);
  out_.flush();
  DTCL_CHECK(out_.good(), ErrorKind::kIo, path_, "write failed (disk full?)");
}

}  // namespace dtcl::writers
