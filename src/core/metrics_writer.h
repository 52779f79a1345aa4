// Machine-readable metrics: one JSON object per line (metrics.jsonl), used by
// training, evaluation and benchmarks. Each line is flushed as it is written.
//
//   dtcl::MetricsWriter mw(work_dir + "/metrics.jsonl");
//   mw.write({{"kind", "train"}, {"iter", 10}, {"loss", 1.25}});
#pragma once

#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

namespace dtcl {

class MetricsWriter {
 public:
  /// Opens `path` for appending; throws dtcl::Error(kIo) if it cannot.
  explicit MetricsWriter(const std::string& path, bool append = true);
  void write(const nlohmann::json& record);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::mutex mutex_;
};

/// Reads every record of a metrics.jsonl file (skipping a torn last line).
std::vector<nlohmann::json> read_metrics(const std::string& path);

}  // namespace dtcl
