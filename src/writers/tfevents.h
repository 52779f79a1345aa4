// TensorBoard event files (scalars) written without TensorFlow: the TFRecord
// framing (length, masked CRC32C of the length, payload, masked CRC32C of the
// payload) around hand-encoded `Event` / `Summary` protobuf messages.
//
//   TfEventsWriter tb(work_dir + "/tb");          // events.out.tfevents.<t>.<host>
//   tb.add_scalar("train/loss", 1.25, /*step=*/10);
//
// Each record is flushed as it is written, so TensorBoard can follow a run.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace dtcl::writers {

/// CRC-32C (Castagnoli) of `n` bytes; crc32c("123456789") == 0xE3069283.
uint32_t crc32c(const void* data, size_t n);
/// TFRecord's masked CRC: ((c >> 15) | (c << 17)) + 0xa282ead8.
uint32_t masked_crc32c(const void* data, size_t n);

/// The serialised `Event{wall_time, step, summary{value{tag, simple_value}}}`.
std::string encode_scalar_event(double wall_time, int64_t step, const std::string& tag,
                                float value);
/// The serialised `Event{wall_time, file_version: "brain.Event:2"}`.
std::string encode_version_event(double wall_time);
/// One TFRecord frame around `payload`.
std::string frame_record(const std::string& payload);

/// One decoded scalar (for tests and `dtcl plot`).
struct TfScalar {
  std::string tag;
  int64_t step = 0;
  float value = 0;
  double wall_time = 0;
};
/// Reads every scalar of an event file, checking both CRCs of every record;
/// throws dtcl::Error(kData, path) on a corrupt record (a torn last record is
/// ignored).
std::vector<TfScalar> read_tfevents_scalars(const std::string& path);

class TfEventsWriter {
 public:
  /// Creates `dir` and a new event file in it; throws dtcl::Error(kIo).
  explicit TfEventsWriter(const std::string& dir);
  void add_scalar(const std::string& tag, double value, int64_t step);
  const std::string& path() const { return path_; }

 private:
  void write_record(const std::string& payload);
  std::string path_;
  std::ofstream out_;
};

}  // namespace dtcl::writers
