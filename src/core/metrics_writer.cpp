#include "core/metrics_writer.h"

#include "core/error.h"

namespace dtcl {

MetricsWriter::MetricsWriter(const std::string& path, bool append)
    : path_(path), out_(path, append ? std::ios::app : std::ios::trunc) {
  DTCL_CHECK(out_.good(), ErrorKind::kIo, path, "cannot open metrics file for writing");
}

void MetricsWriter::write(const nlohmann::json& record) {
  std::lock_guard<std::mutex> lock(mutex_);
  out_ << record.dump() << '\n';
  out_.flush();
  DTCL_CHECK(out_.good(), ErrorKind::kIo, path_, "write failed (disk full?)");
}

std::vector<nlohmann::json> read_metrics(const std::string& path) {
  std::ifstream in(path);
  DTCL_CHECK(in.good(), ErrorKind::kIo, path, "cannot open metrics file");
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) continue;
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace dtcl
